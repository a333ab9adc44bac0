# bench: see docs/STATUS.md
