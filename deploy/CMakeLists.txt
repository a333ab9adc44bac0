# deploy: see docs/STATUS.md
