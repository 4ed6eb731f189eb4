"""Runs Python unittest names and tells ctest about skips: exit 77 (the tests' SKIP_RETURN_CODE)
when something was skipped and nothing failed, after printing each reason, so that ctest reports
the test as Skipped instead of Passed. Usage: rcunittest.py MODULE[.Class[.test]] ..."""
import os
import sys
import unittest

SKIP_RETURN_CODE = 77


def main(names):
    sys.path.insert(0, os.getcwd())  # the test modules live in the working directory, as with -m unittest
    suite = unittest.defaultTestLoader.loadTestsFromNames(names)
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    if not result.wasSuccessful():
        return 1
    if result.skipped:
        for test, why in result.skipped:
            print("SKIPPED %s: %s" % (test.id(), why))
        return SKIP_RETURN_CODE
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
