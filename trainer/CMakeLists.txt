# trainer: see docs/STATUS.md
