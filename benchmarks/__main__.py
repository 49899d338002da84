"""`python -m benchmarks` (from the checkout): the cloth step benchmark table (benchmarks/cloth.py),
then the run engine's overhead table (benchmarks/run_overhead.py: a `run` step against a stepper
step at 18x16, 128x128, 512x512). `python -m benchmarks run [...]` gives the second alone;
`python -m benchmarks loop [...]` times each step of the user's loop (benchmarks/loop.py).
The evaluator benchmark is `python benchmarks/bench_evaluator.py`."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cloth import main  # noqa: E402
import run_overhead  # noqa: E402

if sys.argv[1:2] == ["loop"]:
    import loop  # noqa: E402
    sys.exit(loop.main(sys.argv[2:]))
if sys.argv[1:2] == ["run"]:
    sys.exit(run_overhead.main(sys.argv[2:]))
status = main()
sys.exit(status or run_overhead.main([]))
