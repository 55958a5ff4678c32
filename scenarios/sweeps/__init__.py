"""Grid / random sweeps of any scenario: planning, execution (local or Ray), the command."""
