"""Shared set-up of the CLI tests: the arguments CTest passes (--bin, --source, --keep), the
shared data folder, a scratch folder, running a tool, and counting checks."""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile


class Harness:
    def __init__(self, name):
        ap = argparse.ArgumentParser()
        ap.add_argument("--bin", required=True)
        ap.add_argument("--source", required=True)
        ap.add_argument("--keep", action="store_true")
        self.args = ap.parse_args()
        self.name = name
        self.bin = self.args.bin
        self.data = os.environ.get("GEOMESH_SHARED_DATA",
                                   os.path.join(self.args.source, "..", "shared", "data"))
        self.tmp = tempfile.mkdtemp(prefix=f"geomesh_{name}_")
        self.passed = self.failed = self.skipped = 0

    def run(self, tool, *argv, timeout=600):
        p = subprocess.run([os.path.join(self.bin, tool), *argv], capture_output=True, timeout=timeout)
        return p.returncode, p.stdout, p.stderr.decode(errors="replace")

    def check(self, name, cond, detail=""):
        if cond:
            self.passed += 1
        else:
            self.failed += 1
            print(f"FAIL {name}: {detail}")
        return bool(cond)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def skip(self, what, folder):
        self.skipped += 1
        print(f"SKIP {what}: {folder} is absent")

    def finish(self):
        print(f"test_{self.name}: {self.passed} passed, {self.failed} failed, {self.skipped} skipped")
        if not self.args.keep:
            shutil.rmtree(self.tmp, ignore_errors=True)
        sys.exit(1 if self.failed else 0)
