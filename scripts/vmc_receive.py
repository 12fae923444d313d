#!/usr/bin/env python3
"""A minimal VMC receiver that checks what `gombf track --vmc` sends (README "Live streaming").

    python3 scripts/vmc_receive.py --port 39539 --report vmc.json &   # start it first
    gombf track VIDEO ... --vmc 127.0.0.1:39539 --out run
    # it stops after --idle seconds without a datagram; then, to compare with what the files say:
    python3 scripts/vmc_receive.py --check vmc.json --csv run/tracking.csv

Python's standard library only: the OSC decoder below is written from the OSC 1.0 specification,
independently of gombf's encoder. Every datagram must be one bundle of well-formed messages; a frame is
the messages up to and including /VMC/Ext/T. The report counts frames, tracked (/VMC/Ext/OK 1) and lost
(OK 0) ones, and every violation: a datagram over --max-bytes, a tracked frame without the 52 Perfect Sync
names in order, a value outside [0, 1], messages out of order, a quaternion whose norm is not 1, a lost
frame that carries values. With --csv it also compares each received frame with the run's tracking.csv:
same frames, same success flags, T = timestamp_ms / 1000, JawOpen = clamp(jawOpen) and CheekPuff =
clamp(mean(cheekPuff_L, cheekPuff_R)).
"""
import argparse
import csv
import json
import math
import socket
import struct
import sys

ARKIT = ("eyeBlinkLeft eyeLookDownLeft eyeLookInLeft eyeLookOutLeft eyeLookUpLeft eyeSquintLeft eyeWideLeft "
         "eyeBlinkRight eyeLookDownRight eyeLookInRight eyeLookOutRight eyeLookUpRight eyeSquintRight eyeWideRight "
         "jawForward jawLeft jawRight jawOpen mouthClose mouthFunnel mouthPucker mouthLeft mouthRight "
         "mouthSmileLeft mouthSmileRight mouthFrownLeft mouthFrownRight mouthDimpleLeft mouthDimpleRight "
         "mouthStretchLeft mouthStretchRight mouthRollLower mouthRollUpper mouthShrugLower mouthShrugUpper "
         "mouthPressLeft mouthPressRight mouthLowerDownLeft mouthLowerDownRight mouthUpperUpLeft mouthUpperUpRight "
         "browDownLeft browDownRight browInnerUp browOuterUpLeft browOuterUpRight cheekPuff cheekSquintLeft "
         "cheekSquintRight noseSneerLeft noseSneerRight tongueOut").split()
PERFECT_SYNC = [name[0].upper() + name[1:] for name in ARKIT]
TRACKED_ORDER = ["/VMC/Ext/Blend/Val"] * 52 + ["/VMC/Ext/Blend/Apply", "/VMC/Ext/Bone/Pos", "/VMC/Ext/Root/Pos",
                                              "/VMC/Ext/OK", "/VMC/Ext/T"]
LOST_ORDER = ["/VMC/Ext/OK", "/VMC/Ext/T"]


def padded_string(data, offset, end):
    nul = data.index(b"\0", offset, end)
    text = data[offset:nul].decode("ascii")
    nxt = offset + (len(text) // 4 + 1) * 4
    if nxt > end or any(data[nul:nxt]):
        raise ValueError("bad string padding")
    return text, nxt


def decode_message(data, offset, end):
    address, offset = padded_string(data, offset, end)
    tags, offset = padded_string(data, offset, end)
    if not address.startswith("/") or not tags.startswith(","):
        raise ValueError("bad address or type tags")
    args = []
    for tag in tags[1:]:
        if tag == "s":
            value, offset = padded_string(data, offset, end)
        elif tag in "if":
            value = struct.unpack(">i" if tag == "i" else ">f", data[offset:offset + 4])[0]
            offset += 4
        else:
            raise ValueError("type tag %r" % tag)
        args.append(value)
    if offset != end:
        raise ValueError("trailing bytes in a message")
    return address, tags[1:], args


def decode_bundle(data):
    if len(data) < 16 or data[:8] != b"#bundle\0":
        raise ValueError("not a bundle")
    messages, offset = [], 16
    while offset < len(data):
        (size,) = struct.unpack(">i", data[offset:offset + 4])
        offset += 4
        if size <= 0 or size % 4 or offset + size > len(data):
            raise ValueError("bad element size")
        messages.append(decode_message(data, offset, offset + size))
        offset += size
    return messages


def check_frame(messages, problems, index):
    addresses = [m[0] for m in messages]
    ok = messages[-2][2][0] if len(messages) >= 2 and messages[-2][0] == "/VMC/Ext/OK" else None
    frame = {"tracked": ok == 1, "t": messages[-1][2][0]}
    if ok == 1:
        if addresses != TRACKED_ORDER:
            problems.append("frame %d: messages out of order" % index)
            return frame
        names = [m[2][0] for m in messages[:52]]
        values = [m[2][1] for m in messages[:52]]
        if names != PERFECT_SYNC:
            problems.append("frame %d: blendshape names differ" % index)
        if any(not (0.0 <= v <= 1.0) for v in values):
            problems.append("frame %d: a value outside [0, 1]" % index)
        head = messages[53][2]
        if head[0] != "Head" or messages[53][1] != "sfffffff":
            problems.append("frame %d: bad Head bone" % index)
        norm = math.sqrt(sum(q * q for q in head[4:8]))
        if abs(norm - 1) > 1e-5:
            problems.append("frame %d: quaternion norm %.7f" % (index, norm))
        frame.update(values=dict(zip(names, values)), head=head[1:8], quaternion_norm=norm)
    elif ok == 0:
        if addresses != LOST_ORDER:
            problems.append("frame %d: a lost frame carries more than OK 0 and T" % index)
    else:
        problems.append("frame %d: no /VMC/Ext/OK before /VMC/Ext/T" % index)
    return frame


def receive(args):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    sock.bind((args.host, args.port))
    sock.settimeout(args.first_timeout)
    problems, frames, pending = [], [], []
    datagrams, largest = 0, 0
    while True:
        try:
            data = sock.recv(65536)
        except socket.timeout:
            break
        sock.settimeout(args.idle)
        datagrams += 1
        largest = max(largest, len(data))
        if len(data) > args.max_bytes:
            problems.append("datagram %d: %d bytes > %d" % (datagrams, len(data), args.max_bytes))
        try:
            messages = decode_bundle(data)
        except ValueError as e:
            problems.append("datagram %d: malformed (%s)" % (datagrams, e))
            continue
        for message in messages:
            pending.append(message)
            if message[0] == "/VMC/Ext/T":
                frames.append(check_frame(pending, problems, len(frames) + 1))
                pending = []
    if pending:
        problems.append("%d messages after the last /VMC/Ext/T" % len(pending))
    report = {"datagrams": datagrams, "largest_datagram_bytes": largest, "frames": len(frames),
              "tracked_frames": sum(f["tracked"] for f in frames),
              "lost_frames": sum(not f["tracked"] for f in frames), "problems": problems, "frame_list": frames}
    with open(args.report, "w") as out:
        json.dump(report, out)
    print(json.dumps({k: v for k, v in report.items() if k != "frame_list"}, indent=1))
    return 0 if not problems else 1


def compare(args):
    report = json.load(open(args.check))
    rows = list(csv.DictReader(open(args.csv)))
    frames = report["frame_list"]
    problems = []
    if len(rows) != len(frames):
        problems.append("%d CSV rows, %d frames received" % (len(rows), len(frames)))
    worst_jaw = worst_puff = worst_t = 0.0
    for row, frame in zip(rows, frames):
        success = row["success"] == "1"
        if success != frame["tracked"]:
            problems.append("frame %s: success %d in the CSV, tracked %d received" % (row["frame"], success,
                                                                                       frame["tracked"]))
            continue
        worst_t = max(worst_t, abs(frame["t"] - float(row["timestamp_ms"]) / 1000))
        if success:
            clamp = lambda x: min(1.0, max(0.0, x))
            worst_jaw = max(worst_jaw, abs(frame["values"]["JawOpen"] - clamp(float(row["jawOpen"]))))
            puff = clamp((float(row["cheekPuff_L"]) + float(row["cheekPuff_R"])) / 2)
            worst_puff = max(worst_puff, abs(frame["values"]["CheekPuff"] - puff))
    # tracking.csv prints δ with 5 decimals and the stream sends float32: they agree to 1e-5.
    if max(worst_jaw, worst_puff) > 1e-5 or worst_t > 1e-3:
        problems.append("values differ: JawOpen %.2g, CheekPuff %.2g, T %.2g" % (worst_jaw, worst_puff, worst_t))
    result = {"csv_rows": len(rows), "csv_tracked": sum(r["success"] == "1" for r in rows),
              "received_frames": len(frames), "received_tracked": report["tracked_frames"],
              "largest_abs_difference": {"JawOpen": worst_jaw, "CheekPuff": worst_puff, "T_seconds": worst_t},
              "problems": problems + report["problems"]}
    print(json.dumps(result, indent=1))
    return 0 if not result["problems"] else 1


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=39539)
    parser.add_argument("--report", default="vmc_report.json", help="write the received frames here")
    parser.add_argument("--max-bytes", type=int, default=1500, help="largest datagram allowed")
    parser.add_argument("--first-timeout", type=float, default=120, help="seconds to wait for the first datagram")
    parser.add_argument("--idle", type=float, default=5, help="stop after this many seconds without a datagram")
    parser.add_argument("--check", help="a report to compare with --csv instead of receiving")
    parser.add_argument("--csv", help="the run's tracking.csv (with --check)")
    args = parser.parse_args()
    sys.exit(compare(args) if args.check else receive(args))


if __name__ == "__main__":
    main()
