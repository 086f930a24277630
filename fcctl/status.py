"""How a run ended: the status values of stage records, run summaries, sweeps and comparisons.

One definition for every layer that writes or reads a status (the stage record and its log,
`summary.json` of a run, a sweep's records, a comparison's results), so that a reader never
compares against a spelling of its own. The values are part of the file contracts
(docs/design.md §5).
"""

from __future__ import annotations

#: A stage (or every stage of a run, every run of a study) ran to its end.
COMPLETE = "complete"
#: A stage diverged or raised; its log holds what was recorded up to then.
FAILED = "failed"
#: A stage stopped on a signal (Ctrl-C, SIGTERM); not a result, to be run again.
INTERRUPTED = "interrupted"

#: A stage whose process was killed hard (SIGKILL, out of memory) before it could say; set
#: when what it left is recovered (`fcctl recover`), its log then `<stage>.killed/`.
KILLED = "killed"

#: `summary.json` of a run while its stages are running (a run killed hard stays so).
RUNNING = "running"
#: A run of a comparison that has not ended (the comparison was interrupted first).
PENDING = "pending"
#: A sweep with runs not recorded yet (run the same command again to finish it).
INCOMPLETE = "incomplete"
