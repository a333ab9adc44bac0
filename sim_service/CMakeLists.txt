# sim_service: see docs/STATUS.md
