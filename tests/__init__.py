"""cedo's tests, mirroring the packages (tests/kinematics, tests/ergo, tests/moo, tests/studies).

Two words the tests and the history use:

* **reference**: the one plain implementation of an algorithm that a compiled kernel is compared
  with, at a tolerance stated next to the comparison (the same statuses, values or paths within
  it), never bitwise: kernels may sum and sort as numpy does, and the suite must pass on any CPU.
  Bitwise equality is asked only of the same code run twice (same seed, same front; 1 against 2
  workers; a resumed run against an uninterrupted one).
* **fingerprint**: the SHA-256 digests printed by ``python -m bench.fingerprint``, one per built-in
  study, of everything the evaluation of seeded random designs decides (F, G, every plan's status,
  path, D and counts of collision checks, the interventions, the score breakdowns). "Fingerprint
  unchanged" in a commit means the digests before and after it are equal: a refactoring that
  changed no result.
"""
