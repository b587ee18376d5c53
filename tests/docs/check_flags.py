#!/usr/bin/env python3
"""Every command-line flag the docs name exists.

Collects each `--flag` written in README.md and docs/*.md and checks it against the flags the
program lists (`vdb_photon --help` and each command's `--help`), the flags the project's own
scripts and tools take (tools/, pipeline/, scripts/, the Makefile: they define theirs), and a
short list of other programs' flags the docs quote (perf, CMake, GoogleTest, Google
Benchmark). A flag found nowhere is a
promise the program does not keep: the check fails naming the file and line.

    check_flags.py BUILD_DIR SOURCE_DIR      exit 0 ok, 1 a flag the program lacks, 2 usage
"""
import os
import re
import subprocess
import sys

# Other programs' flags the docs quote: perf's and CMake's, and every --gtest_* and
# --benchmark_* (GoogleTest's in the test binary, Google Benchmark's in vdb_photon_bench_micro).
OTHER_PROGRAMS = {"--call-graph", "--no-children", "--sort", "--install", "--prefix", "--target"}
OTHER_PREFIXES = ("--gtest_", "--benchmark_")
FLAG = re.compile(r"(?<![A-Za-z0-9_-])--[a-z][a-z0-9_-]*[a-z0-9]")


def main():
    if len(sys.argv) != 3:
        print("usage: check_flags.py BUILD_DIR SOURCE_DIR", file=sys.stderr)
        return 2
    build, src = sys.argv[1:]
    binary = os.path.join(build, "vdb_photon")
    known = set(OTHER_PROGRAMS)
    for command in ([], ["render"], ["info"], ["compare"], ["photons"], ["merge"]):
        r = subprocess.run([binary] + command + ["--help"], capture_output=True, text=True)
        if r.returncode != 0:
            print("check_flags: %s --help failed (%d): %s" % (" ".join([binary] + command),
                                                             r.returncode, r.stderr.strip()),
                  file=sys.stderr)
            return 1
        known.update(FLAG.findall(r.stdout + r.stderr))
    for folder in ("tools", "pipeline", "scripts"):
        for root, _, files in os.walk(os.path.join(src, folder)):
            for name in files:
                if name.endswith((".py", ".sh", ".cpp")) or "." not in name:
                    with open(os.path.join(root, name), errors="replace") as f:
                        known.update(FLAG.findall(f.read()))
    with open(os.path.join(src, "Makefile")) as f:
        known.update(FLAG.findall(f.read()))

    docs = [os.path.join(src, "README.md")] + sorted(
        os.path.join(src, "docs", n) for n in os.listdir(os.path.join(src, "docs"))
        if n.endswith(".md"))
    bad = []
    for path in docs:
        with open(path) as f:
            for number, line in enumerate(f, 1):
                for flag in FLAG.findall(line):
                    if flag not in known and not flag.startswith(OTHER_PREFIXES):
                        bad.append("%s:%d: %s" % (os.path.relpath(path, src), number, flag))
    for b in bad:
        print("check_flags: %s is named in the docs but no command or tool takes it" % b,
              file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
