"""Process exit codes of every node and command of the bench: the one place (no rclpy)."""

EXIT_OK = 0
# The run failed (its reason on one line); a campaign's bench (infrastructure) failure; a
# report or comparison that cannot read its run.
EXIT_FAILED = 1
EXIT_USAGE = 2          # bad options, scenario, spec or parameters: nothing was flown
EXIT_FAIL_UNDER = 3     # a campaign whose pass rate is below --fail-under
EXIT_WORSE = 4          # a campaign worse than its baseline (paired comparison)
EXIT_INTERRUPTED = 130  # Ctrl-C or SIGTERM (128 + SIGINT, the shell's convention)
