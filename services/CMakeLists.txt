# services: see docs/STATUS.md
