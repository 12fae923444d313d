#include "gombf/io/plot.h"

#include <fmt/format.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"

extern char** environ;

namespace gombf {

namespace {

// A gnuplot single-quoted string: '' is the only escape.
std::string Quoted(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'')
      quoted += "''";
    else if (c == '\n' || c == '\r')
      quoted += ' ';
    else
      quoted += c;
  }
  return quoted + "'";
}

// A label column in inline data: gnuplot takes double-quoted fields whole (spaces included).
std::string DataLabel(const std::string& text) {
  std::string label = "\"";
  for (char c : text) label += c == '"' ? '\'' : (c == '\n' || c == '\r') ? ' ' : c;
  return label + "\"";
}

std::string Number(double value) { return std::isfinite(value) ? fmt::format("{}", value) : "NaN"; }

std::string TerminalLines(int width, int height) {
  // pngcairo draws anti-aliased lines; the libgd png terminal is the fallback on minimal builds.
  return fmt::format(
      "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {{\n"
      "  set terminal pngcairo size {0},{1} font 'sans,11' noenhanced\n"
      "}} else {{\n"
      "  set terminal png size {0},{1} noenhanced\n"
      "}}\n",
      width, height);
}

std::filesystem::path TemporaryPng(const std::filesystem::path& png) {
  return png.string() + ".partial." + std::to_string(getpid()) + ".png";
}

void Render(const std::filesystem::path& png, const std::string& body, int width, int height, const std::string& what) {
  GOMBF_CHECK(width >= 64 && height >= 64, "{}: plot size {}x{} is too small", png.string(), width, height);
  std::error_code error;
  GOMBF_CHECK(!std::filesystem::is_directory(png, error), "{}: is a folder, so the plot cannot be written",
              png.string());
  if (png.has_parent_path()) {
    std::filesystem::create_directories(png.parent_path(), error);
    GOMBF_CHECK(!error, "{}: cannot create its folder ({})", png.string(), error.message());
  }
  const auto temp = TemporaryPng(png);
  const std::string script =
      TerminalLines(width, height) + "set output " + Quoted(temp.string()) + "\n" + body + "unset output\n";
  try {
    RunGnuplot(script, what + " " + png.string());
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    throw;
  }
  GOMBF_CHECK(std::filesystem::is_regular_file(temp) && std::filesystem::file_size(temp) > 0,
              "{}: gnuplot wrote no image", png.string());
  std::filesystem::rename(temp, png, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    Fail("{}: cannot be written ({})", png.string(), error.message());
  }
}

std::string RangeLine(const char* axis, const std::optional<std::pair<double, double>>& range) {
  if (!range) return "";
  return fmt::format("set {}range [{}:{}]\n", axis, range->first, range->second);
}

}  // namespace

std::filesystem::path FindGnuplot() {
  const char* path_env = std::getenv("PATH");
  std::stringstream dirs(path_env ? path_env : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const auto candidate = std::filesystem::path(dir) / "gnuplot";
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  Fail("gnuplot not found on PATH: plots need it (Debian package gnuplot-nox)");
}

void RunGnuplot(const std::string& script, const std::string& what_for) {
  const auto gnuplot = FindGnuplot();
  // The script and gnuplot's stderr go to temporary files: no shell, so no quoting issues.
  const auto temp_dir = std::filesystem::temp_directory_path();
  const std::string stem = fmt::format("gombf-plot-{}-{}", getpid(), reinterpret_cast<uintptr_t>(&script));
  const auto script_path = temp_dir / (stem + ".gp");
  const auto error_path = temp_dir / (stem + ".err");
  {
    std::ofstream out(script_path);
    GOMBF_CHECK(out.good(), "{}: cannot write the gnuplot script {}", what_for, script_path.string());
    out << script;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, error_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  std::string program = gnuplot.string(), script_arg = script_path.string();
  char* argv[] = {program.data(), script_arg.data(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  if (spawned == 0) waitpid(pid, &status, 0);
  std::string errors;
  {
    std::ifstream in(error_path);
    std::stringstream buffer;
    buffer << in.rdbuf();
    errors = buffer.str();
  }
  std::error_code ignored;
  std::filesystem::remove(script_path, ignored);
  std::filesystem::remove(error_path, ignored);
  GOMBF_CHECK(spawned == 0, "{}: cannot run {}: {}", what_for, program, std::strerror(spawned));
  GOMBF_CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0, "{}: gnuplot failed (status {}): {}", what_for,
              WIFEXITED(status) ? WEXITSTATUS(status) : -1, errors.substr(0, 2000));
}

void WriteLinePlot(const std::filesystem::path& png, const LinePlot& plot) {
  GOMBF_CHECK(!plot.series.empty(), "{}: line plot '{}' has no series", png.string(), plot.title);
  std::string body;
  for (size_t s = 0; s < plot.series.size(); ++s) {
    const PlotSeries& series = plot.series[s];
    GOMBF_CHECK(series.x.size() == series.y.size(), "{}: series '{}' has {} x values and {} y values", png.string(),
                series.name, series.x.size(), series.y.size());
    body += fmt::format("$series{} << EOD\n", s);
    for (size_t i = 0; i < series.x.size(); ++i)
      body += fmt::format("{} {}\n", Number(series.x[i]), Number(series.y[i]));
    body += "EOD\n";
  }
  body += "set title " + Quoted(plot.title) + "\n";
  body += "set xlabel " + Quoted(plot.x_label) + "\nset ylabel " + Quoted(plot.y_label) + "\n";
  body += "set grid\n";
  body += plot.legend == "off" ? "unset key\n" : "set key " + plot.legend + " box opaque\n";
  if (plot.log_y) body += "set logscale y\n";
  if (plot.integer_x_ticks) body += "set xtics 1\n";
  body += RangeLine("x", plot.x_range) + RangeLine("y", plot.y_range);
  body += "plot ";
  for (size_t s = 0; s < plot.series.size(); ++s) {
    if (s) body += ", \\\n     ";
    body += fmt::format("$series{} using 1:2 with {} lw 2 title {}", s,
                        plot.markers ? "linespoints pt 7 ps 0.8" : "lines", Quoted(plot.series[s].name));
  }
  body += "\n";
  Render(png, body, plot.width_px, plot.height_px, "line plot");
}

void WriteBarPlot(const std::filesystem::path& png, const BarPlot& plot) {
  GOMBF_CHECK(!plot.series.empty() && !plot.categories.empty(), "{}: bar plot '{}' has no data", png.string(),
              plot.title);
  std::string body = "$bars << EOD\n";
  for (size_t c = 0; c < plot.categories.size(); ++c) {
    body += DataLabel(plot.categories[c]);
    for (const BarSeries& series : plot.series) {
      GOMBF_CHECK(series.values.size() == plot.categories.size(), "{}: bar series '{}' has {} values for {} categories",
                  png.string(), series.name, series.values.size(), plot.categories.size());
      body += ' ';
      body += Number(series.values[c]);
    }
    body += "\n";
  }
  body += "EOD\n";
  body += "set title " + Quoted(plot.title) + "\nset ylabel " + Quoted(plot.y_label) + "\n";
  body += "set style data histograms\nset style histogram clustered gap 1\nset style fill solid 0.85 border -1\n";
  body += "set boxwidth 0.9\nset grid ytics\nset key top left box opaque\n";
  // Labels that would not fit side by side (about 7 px per character at this font) are turned.
  size_t label_chars = 0;
  for (const auto& category : plot.categories) label_chars += category.size() + 2;
  if (label_chars * 7 > static_cast<size_t>(plot.width_px) * 4 / 5) {
    body += "set xtics rotate by -45 font ',9'\n";
    body += "set bmargin 8\n";
  }
  body += RangeLine("y", plot.y_range);
  if (!plot.y_range) body += "set yrange [0:*]\n";
  if (plot.reference_y)
    body +=
        fmt::format("set arrow from graph 0, first {0} to graph 1, first {0} nohead dt 2 lw 2 lc rgb '#cc0000' front\n",
                    *plot.reference_y) +
        (plot.reference_label.empty()
             ? std::string()
             : fmt::format("set label {} at graph 0.99, first {} right offset 0,0.6 tc rgb '#cc0000' front\n",
                           Quoted(plot.reference_label), *plot.reference_y));
  body += "plot ";
  for (size_t s = 0; s < plot.series.size(); ++s) {
    if (s) body += ", \\\n     ";
    body += fmt::format("$bars using {}{} title {}", s + 2, s == 0 ? ":xtic(1)" : "", Quoted(plot.series[s].name));
  }
  body += "\n";
  Render(png, body, plot.width_px, plot.height_px, "bar plot");
}

}  // namespace gombf
