#include "gombf/core/binary_file.h"

#include <libdeflate.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>

#include "gombf/core/readable_file.h"

namespace gombf {

void ByteWriter::PutString(std::string_view text) {
  Put<uint64_t>(text.size());
  buffer_.insert(buffer_.end(), text.begin(), text.end());
}

std::string ByteReader::GetString() {
  const uint64_t size = Get<uint64_t>();
  Need(size, "string");
  std::string text(reinterpret_cast<const char*>(bytes_.data() + offset_), size);
  offset_ += size;
  return text;
}

std::span<const uint8_t> ByteReader::GetBytes(size_t count) {
  Need(count, "byte block");
  const auto block = bytes_.subspan(offset_, count);
  offset_ += count;
  return block;
}

void ByteReader::Need(size_t count, std::string_view what) const {
  GOMBF_CHECK(count <= Remaining(), "{}: truncated: a {} needs {} bytes at offset {} but only {} are left", context_,
              what, count, offset_, Remaining());
}

void ByteReader::ExpectEnd() const { GOMBF_CHECK(AtEnd(), "{}: {} unexpected trailing bytes", context_, Remaining()); }

bool Container::HasSection(std::string_view tag) const {
  for (const auto& section : sections)
    if (section.tag == tag) return true;
  return false;
}

const ContainerSection& Container::Section(std::string_view tag, std::string_view file_for_errors) const {
  for (const auto& section : sections)
    if (section.tag == tag) return section;
  Fail("{}: required section '{}' is missing", file_for_errors, tag);
}

bool ContainerView::HasSection(std::string_view tag) const {
  for (const auto& section : sections)
    if (section.tag == tag) return true;
  return false;
}

const ContainerSectionView& ContainerView::Section(std::string_view tag, std::string_view file_for_errors) const {
  for (const auto& section : sections)
    if (section.tag == tag) return section;
  Fail("{}: required section '{}' is missing", file_for_errors, tag);
}

ContainerSection MakeSection(std::string tag, ByteWriter&& writer) {
  return {std::move(tag), std::move(writer.bytes())};
}

ByteReader ContainerView::SectionReader(std::string_view tag, std::string_view file_for_errors) const {
  return ByteReader(Section(tag, file_for_errors).bytes, fmt::format("{} section {}", file_for_errors, tag));
}

// libdeflate's CRC-32 (zlib's polynomial and values) folds with PCLMULQDQ: 2-3x zlib's speed on this
// machine, and every `gombf track` start checks ~150 MB of model, tracker and predictor cache.
uint32_t Crc32(std::span<const uint8_t> bytes) { return libdeflate_crc32(0, bytes.data(), bytes.size()); }

uint64_t Fingerprint64(std::span<const uint8_t> bytes, uint64_t seed) {
  uint64_t hash = seed;
  for (uint8_t byte : bytes) {
    hash ^= byte;
    hash *= 0x100000001b3ull;
  }
  return hash;
}

std::vector<uint8_t> EncodeContainer(const Container& container) {
  GOMBF_CHECK(container.magic.size() == 8, "container magic '{}' must be 8 characters", container.magic);
  ByteWriter writer;
  for (char c : container.magic) writer.Put<char>(c);
  writer.Put<uint32_t>(container.version);
  writer.Put<uint32_t>(static_cast<uint32_t>(container.sections.size()));
  for (const auto& section : container.sections) {
    GOMBF_CHECK(section.tag.size() == 4, "section tag '{}' must be 4 characters", section.tag);
    for (char c : section.tag) writer.Put<char>(c);
    writer.Put<uint64_t>(section.bytes.size());
    writer.bytes().insert(writer.bytes().end(), section.bytes.begin(), section.bytes.end());
  }
  writer.Put<uint32_t>(Crc32(writer.bytes()));
  return std::move(writer.bytes());
}

ContainerView DecodeContainerView(std::span<const uint8_t> bytes, std::string_view expected_magic, uint32_t min_version,
                                  uint32_t max_version, const std::string& name) {
  constexpr size_t kHeader = 8 + 4 + 4;
  GOMBF_CHECK(bytes.size() >= kHeader + 4, "{}: not a gombf file: only {} bytes", name, bytes.size());
  const std::string magic(reinterpret_cast<const char*>(bytes.data()), 8);
  GOMBF_CHECK(magic == expected_magic, "{}: wrong file type: magic is '{}', expected '{}'", name, magic,
              expected_magic);
  uint32_t stored_crc;
  std::memcpy(&stored_crc, bytes.data() + bytes.size() - 4, 4);
  const uint32_t actual_crc = Crc32(bytes.first(bytes.size() - 4));
  ByteReader reader(bytes.first(bytes.size() - 4), name);
  for (int i = 0; i < 8; ++i) reader.Get<char>();
  ContainerView container;
  container.magic = magic;
  container.version = reader.Get<uint32_t>();
  // Checksum first: a flipped bit in the version field is corruption, not a newer format.
  GOMBF_CHECK(stored_crc == actual_crc,
              "{}: corrupt: checksum mismatch (stored {:08x}, computed {:08x}): the file is damaged or truncated "
              "({} bytes)",
              name, stored_crc, actual_crc, bytes.size());
  GOMBF_CHECK(container.version >= min_version && container.version <= max_version,
              "{}: format version {} is not supported (this build reads versions {} to {})", name, container.version,
              min_version, max_version);
  const uint32_t section_count = reader.Get<uint32_t>();
  GOMBF_CHECK(section_count < 4096, "{}: corrupt: {} sections", name, section_count);
  for (uint32_t i = 0; i < section_count; ++i) {
    ContainerSectionView section;
    for (int c = 0; c < 4; ++c) section.tag.push_back(reader.Get<char>());
    const uint64_t size = reader.Get<uint64_t>();
    GOMBF_CHECK(size <= reader.Remaining(), "{}: truncated: section '{}' claims {} bytes, {} left", name, section.tag,
                size, reader.Remaining());
    section.bytes = reader.GetBytes(size);
    container.sections.push_back(std::move(section));
  }
  reader.ExpectEnd();
  return container;
}

Container DecodeContainer(std::span<const uint8_t> bytes, std::string_view expected_magic, uint32_t min_version,
                          uint32_t max_version, const std::string& name) {
  const ContainerView view = DecodeContainerView(bytes, expected_magic, min_version, max_version, name);
  Container container;
  container.magic = view.magic;
  container.version = view.version;
  for (const auto& section : view.sections)
    container.sections.push_back({section.tag, std::vector<uint8_t>(section.bytes.begin(), section.bytes.end())});
  return container;
}

std::vector<uint8_t> ReadFileBytes(const std::filesystem::path& path) {
  // Type and permission first: a directory's or a pipe's size reads as -1 (std::bad_alloc before).
  CheckReadableFile(path, "", /*allow_empty=*/true);
  std::ifstream in(path, std::ios::binary);
  GOMBF_CHECK(in.good(), "{}: cannot open file for reading", path.string());
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  GOMBF_CHECK(end >= 0, "{}: cannot determine the file's size", path.string());
  const auto size = static_cast<size_t>(end);
  in.seekg(0);
  std::vector<uint8_t> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  GOMBF_CHECK(in.good() || size == 0, "{}: read error", path.string());
  return bytes;
}

MappedFile::MappedFile(const std::filesystem::path& path) {
  CheckReadableFile(path, "", /*allow_empty=*/true);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  GOMBF_CHECK(fd >= 0, "{}: cannot open file for reading", path.string());
  struct stat status {};
  if (::fstat(fd, &status) != 0 || !S_ISREG(status.st_mode)) {
    ::close(fd);
    Fail("{}: not a regular file", path.string());
  }
  size_ = static_cast<size_t>(status.st_size);
  if (size_ > 0) {
    void* mapping = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (mapping == MAP_FAILED) {
      ::close(fd);
      Fail("{}: cannot map the file into memory", path.string());
    }
    data_ = static_cast<const uint8_t*>(mapping);
  }
  ::close(fd);  // the mapping keeps the file's pages
}

MappedFile::~MappedFile() {
  if (data_) ::munmap(const_cast<uint8_t*>(data_), size_);
}

void WriteFileAtomically(const std::filesystem::path& path, std::span<const uint8_t> bytes) {
  std::error_code error;
  // Checked first so a folder in the way leaves no temporary file and no raw filesystem message.
  GOMBF_CHECK(!std::filesystem::is_directory(path, error), "{}: is a folder, so the file cannot be written",
              path.string());
  if (path.has_parent_path()) {
    std::filesystem::create_directories(path.parent_path(), error);
    GOMBF_CHECK(!error, "{}: cannot create its folder {} ({})", path.string(), path.parent_path().string(),
                error.message());
  }
  // Unique per process: two processes may write the same file (parallel tests); the rename decides.
  const std::filesystem::path temp = path.string() + ".partial." + std::to_string(getpid());
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    GOMBF_CHECK(out.good(), "{}: cannot open the file for writing", path.string());
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out.good()) {
      out.close();
      std::filesystem::remove(temp, error);
      Fail("{}: write failed (disk full?)", path.string());
    }
  }
  std::filesystem::rename(temp, path, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    Fail("{}: cannot be written ({})", path.string(), error.message());
  }
}

void WriteTextFileAtomically(const std::filesystem::path& path, std::string_view text) {
  WriteFileAtomically(path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

void WriteContainer(const std::filesystem::path& path, const Container& container) {
  WriteFileAtomically(path, EncodeContainer(container));
}

Container ReadContainer(const std::filesystem::path& path, std::string_view expected_magic, uint32_t min_version,
                        uint32_t max_version) {
  CheckReadableFile(path);
  const auto bytes = ReadFileBytes(path);
  return DecodeContainer(bytes, expected_magic, min_version, max_version, path.string());
}

}  // namespace gombf
