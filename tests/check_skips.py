"""Fails CI on a test that did not run: reads ctest's JUnit report (ctest --output-junit) and
exits 1 if any test was skipped or not run, except the real-data tests when ../shared/data is
absent (they say "real data" in their output). Usage: check_skips.py REPORT.xml PROJECT_ROOT"""
import os
import sys
import xml.etree.ElementTree as ET


def main():
    report, root = sys.argv[1], sys.argv[2]
    data = os.path.normpath(os.path.join(root, "..", "shared", "data"))
    have_data = os.path.isdir(data) and bool(os.listdir(data))
    allowed, bad = [], []
    for case in ET.parse(report).getroot().iter("testcase"):
        skipped = case.find("skipped")
        if case.get("status") != "notrun" and skipped is None:
            continue
        name = case.get("name")
        why = skipped.get("message", "") if skipped is not None else "not run"
        out = case.findtext("system-out") or ""
        last = [l for l in out.splitlines() if l.strip()][-3:]
        if not have_data and "real data" in out:
            allowed.append(name)
        else:
            bad.append("%s (%s): %s" % (name, why, " | ".join(last)[-300:]))
    if allowed:
        print("check_skips: %d real-data test(s) skipped, %s is absent: %s"
              % (len(allowed), data, ", ".join(allowed)))
    if bad:
        print("check_skips: %d test(s) did not run; CI runs every test (as root, with network namespaces "
              "and Xvfb), only real-data tests may skip and only without %s:" % (len(bad), data))
        for b in bad:
            print("  " + b)
        return 1
    print("check_skips: no test skipped%s" % (" other than real-data ones" if allowed else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
