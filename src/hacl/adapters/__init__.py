"""One module per third-party library that hacl reaches into past its public API (rsl-rl, tyro; mjlab's are in
:mod:`hacl.integrations.mjlab`), each listing what it touches, with a contract test pinned to constraints.txt."""
