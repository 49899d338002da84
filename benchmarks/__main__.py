"""`python -m benchmarks` (from the checkout): the cloth step benchmark table (benchmarks/cloth.py).
The evaluator benchmark is `python benchmarks/bench_evaluator.py`."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cloth import main  # noqa: E402

sys.exit(main())
