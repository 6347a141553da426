#!/usr/bin/env python3
"""Instructions per call of the sbw C ABI's step functions on the Cortex-M4F,
from qemu's per-instruction execution trace.

qemu-system-arm 7.2 run with `-singlestep -d exec,nochain` logs one
`Trace ...: 0x... [cs_base/PC/flags/cflags] symbol` line per executed
instruction (one instruction per translation block, no chaining). A call
is counted from the line whose PC is the function's entry (from
`arm-none-eabi-nm`) up to, not including, the first line whose PC is one of
its return addresses (the instruction after each `bl <function>` in
`arm-none-eabi-objdump -d`): everything the call executes, callees
included, its own return instruction included.

The method is checked first on `calib_loop` (main.c), a loop whose
instructions are read from the disassembly here: `subs`, `bne` per
iteration and `bx lr`, so n iterations are 2 n + 1 instructions. The
count must equal that exactly, or this script fails.

Also a static check: no function reachable from a step function through
`bl`/`b.w` in the disassembly is a Rust panic entry (`core::panicking`,
`unwrap_failed`): the per-period path cannot panic.

`code [B]` is the size of the step function and everything it can call
(its path's share of `.text`).

Second method (`--tb`): the same run with qemu's ordinary translation
blocks (`-d in_asm,exec,nochain`): each executed block counts the
instructions of its `IN:` listing. Every call's count must be identical to
the per-instruction count, or this script fails.

Usage: count_instructions.py ELF TRACE [--tb TB_TRACE] [--json OUT]
"""
import argparse
import json
import re
import subprocess
import sys
from collections import defaultdict

STEPS = [
    "sbw_open_loop_f32_step",
    "sbw_torque_f32_step",
    "sbw_position_f32_step",
    "sbw_switchable_f32_step",
    "sbw_switchable_f32_switch",
    "sbw_limit_cycle_f32_observe",
]
CALIB = "calib_loop"
CALIB_N = 1000  # main.c: calib_loop(1000u)
SEGMENT = 500  # main.c: the switchable schedule changes every 500 periods
SCHEDULE = ["torque", "position", "open_loop", "torque"]


def tool(*args):
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def symbols(elf):
    """name -> (address, size) of the functions (Thumb bit cleared)."""
    out = {}
    for line in tool("arm-none-eabi-nm", "-S", elf).splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tTwW":
            out[parts[3]] = (int(parts[0], 16) & ~1, int(parts[1], 16))
    return out


def disassembly(elf):
    """name -> [(address, mnemonic, operands)] of every function."""
    funcs = defaultdict(list)
    current = None
    head = re.compile(r"^([0-9a-f]+) <(.+)>:$")
    for line in tool("arm-none-eabi-objdump", "-d", "--no-show-raw-insn", elf).splitlines():
        m = head.match(line)
        if m:
            current = m.group(2)
            continue
        m = re.match(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if m and current:
            funcs[current].append((int(m.group(1), 16), m.group(2), m.group(3)))
    return funcs


def call_sites(funcs, name):
    """(call addresses, return addresses) of the `bl <name>` calls: a
    return address is the instruction after the call."""
    sites, rets = set(), set()
    for body in funcs.values():
        for i, (addr, mnem, ops) in enumerate(body):
            if mnem.startswith("bl") and not mnem.startswith("blx") and ops.endswith(f"<{name}>"):
                sites.add(addr)
                rets.add(body[i + 1][0] if i + 1 < len(body) else addr + 4)
    return sites, rets


def callees(funcs, name):
    """Functions reachable from `name` through direct branches to other
    functions (`bl`, and `b`/`b.w` tail calls to another symbol)."""
    seen, todo = set(), [name]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        for _, mnem, ops in funcs.get(f, []):
            m = re.search(r"<([^+>]+)>$", ops)
            if m and (mnem.startswith("bl") or mnem.startswith("b")) and m.group(1) != f:
                todo.append(m.group(1))
    return seen


def count_calls(trace, entry, calls, rets, weight, last, only_exec=False):
    """Instructions per call from an exec trace: name -> [count per call]
    (and (name, caller) -> [...] for nested calls). `weight(pc)` is the
    number of instructions one traced line executes, `last(pc)` the
    address of its last one."""
    # A stack of open calls (a law's step runs inside a C-ABI step): every
    # traced instruction counts for each open call; a call closes on the
    # first instruction at one of its return addresses. A call opens at
    # the entry only when the instruction before was one of its `bl`s (a
    # loop may branch back to the entry, as calib_loop's does).
    counts = defaultdict(list)
    frames = []  # [name, count]
    prev = None
    pc_re = re.compile(r"\[[0-9a-f]+/([0-9a-f]+)/")
    with open(trace, "r", errors="replace") as fh:
        for line in fh:
            if only_exec and not line.startswith("Trace"):
                continue
            m = pc_re.search(line)
            if not m:
                continue
            pc = int(m.group(1), 16)
            while frames and pc in rets[frames[-1][0]]:
                name, n = frames.pop()
                counts[name].append(n)
                if frames:
                    counts[(name, frames[-1][0])].append(n)
            w = weight(pc)
            for fr in frames:
                fr[1] += w
            f = entry.get(pc)
            if f is not None and prev in calls[f]:
                frames.append([f, w])
            prev = last(pc)
    if frames:
        sys.exit(f"count: the trace ended inside {frames[-1][0]}")

    return counts


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("elf")
    ap.add_argument("trace", help="-singlestep -d exec,nochain trace (file or fifo)")
    ap.add_argument("--tb", dest="tb_trace", help="-d in_asm,exec,nochain trace: second method")
    ap.add_argument("--json", dest="json_out")
    args = ap.parse_args()
    elf, trace, tb_trace, json_out = args.elf, args.trace, args.tb_trace, args.json_out
    syms = symbols(elf)
    funcs = disassembly(elf)

    # The known loop, from its disassembly.
    # (The assembler pads the naked function with a `nop` after `bx lr`.)
    body = [m for _, m, _ in funcs[CALIB]]
    while body and body[-1] == "nop":
        body.pop()
    if body not in (["subs", "bne.n", "bx"], ["subs", "bne", "bx"]):
        sys.exit(f"count: calib_loop is {body}, not subs/bne/bx: fix the expected count")
    calib_expected = 2 * CALIB_N + 1

    # The Rust law each single-law step wraps (not inlined by LTO: its
    # count, subtracted from the step's, is what the C ABI adds).
    inner = {}
    for key, pat in (("open_loop", "open_loop..OpenLoop"), ("torque", "torque..TorqueControl"),
                     ("position", "position..PositionControl")):
        hits = [f for f in funcs if pat in f and "Controller" in f and "4step" in f]
        if len(hits) == 1:
            inner[key] = hits[0]
    targets = STEPS + [CALIB] + list(inner.values())
    entry = {syms[f][0]: f for f in targets}
    sites = {f: call_sites(funcs, f) for f in targets}
    calls = {f: sites[f][0] for f in targets}
    rets = {f: sites[f][1] for f in targets}
    for f in STEPS + [CALIB]:
        if not rets[f]:
            sys.exit(f"count: no call of {f} found in the disassembly")

    counts = count_calls(trace, entry, calls, rets, lambda pc: 1, lambda pc: pc)
    if tb_trace:
        # The second method: qemu's ordinary translation blocks (no
        # -singlestep), `-d in_asm,exec,nochain`: each executed block counts
        # the instructions its `IN:` listing showed when it was translated.
        sizes = {}
        current = None
        with open(tb_trace, "r", errors="replace") as fh:
            for line in fh:
                if line.startswith("IN:"):
                    current = []
                elif current is not None and line.startswith("0x"):
                    current.append(int(line.split(":")[0], 16))
                elif current is not None and not line.strip():
                    if current:
                        # A block translated again must be the same block.
                        if sizes.get(current[0], (len(current), current[-1])) != (
                                len(current), current[-1]):
                            sys.exit(f"count: block {current[0]:#x} translated twice, differently")
                        sizes[current[0]] = (len(current), current[-1])
                    current = None
        # A call's `bl` ends a block, so a block entered by a call follows
        # one whose last instruction is that `bl`.
        tb_counts = count_calls(tb_trace, entry, calls, rets, lambda pc: sizes[pc][0],
                                lambda pc: sizes[pc][1], only_exec=True)
        for f in STEPS + [CALIB]:
            if tb_counts[f] != counts[f]:
                a, b = counts[f], tb_counts[f]
                sys.exit(f"count: {f}: per-instruction trace and translation-block trace "
                         f"disagree ({len(a)} vs {len(b)} calls, sums {sum(a)} vs {sum(b)})")
        print("second method (translation blocks, sizes from qemu's in_asm listing): "
              "every call's count identical")

    calib = counts[CALIB]
    if calib != [calib_expected]:
        sys.exit(f"count: calib_loop counted {calib}, the disassembly gives {calib_expected}")
    print(f"instruction count checked on calib_loop({CALIB_N}): {calib[0]} = 2*{CALIB_N}+1 "
          "(subs, bne per iteration; bx lr)")

    # No panic on the per-period path: a static call graph is complete
    # only without indirect calls (`blx rN`, `bx rN` other than `bx lr`),
    # so a function with one is reported, not passed.
    panics = {f for f in funcs if "panicking" in f or "unwrap_failed" in f or "panic_" in f}
    for f in STEPS:
        reach = callees(funcs, f)
        bad = reach & panics
        if bad:
            sys.exit(f"count: {f} can reach a panic: {sorted(bad)}")
        indirect = any(m in ("blx", "bx") and o.strip() != "lr"
                       for g in reach for _, m, o in funcs.get(g, []))
        if indirect:
            print(f"{f}: indirect calls, the static panic check does not cover it")
    print("no step function reaches a panic entry through direct calls (disassembly)")

    result = {}
    print(f"{'function':32} {'calls':>6} {'mean':>8} {'min':>6} {'max':>6} {'code [B]':>10}")
    for f in STEPS:
        c = counts[f]
        if not c:
            sys.exit(f"count: {f} was never called")
        code = sum(syms[g][1] for g in callees(funcs, f) if g in syms)
        result[f] = {"calls": len(c), "mean": sum(c) / len(c), "min": min(c), "max": max(c),
                     "code_bytes": code}
        print(f"{f:32} {len(c):6} {sum(c) / len(c):8.1f} {min(c):6} {max(c):6} {code:10}")
    for key, f in inner.items():
        outer = f"sbw_{key}_f32_step"
        c = counts[(f, outer)]
        if c:
            abi = result[outer]["mean"] - sum(c) / len(c)
            result[f"law[{key}]"] = {"calls": len(c), "mean": sum(c) / len(c), "min": min(c),
                                     "max": max(c), "abi": abi}
            print(f"  {outer}: {sum(c) / len(c):.1f} inside the Rust law's step, "
                  f"{abi:.1f} in the C ABI around it")
    sw = counts["sbw_switchable_f32_step"]
    for i, kind in enumerate(SCHEDULE):
        seg = sw[i * SEGMENT + 1:(i + 1) * SEGMENT]  # the switch period aside
        mean = sum(seg) / len(seg)
        result[f"switchable[{i}]"] = {"active": kind, "mean": mean, "min": min(seg),
                                      "max": max(seg)}
        print(f"  switchable, {kind:9} active: mean {mean:7.1f} min {min(seg)} max {max(seg)}")
    if json_out:
        with open(json_out, "w") as fh:
            json.dump(result, fh, indent=1)


if __name__ == "__main__":
    main()
