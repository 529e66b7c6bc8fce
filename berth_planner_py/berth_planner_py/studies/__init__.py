"""Studies built on the planner: the paper's cases, benchmark, feasibility, validation."""
