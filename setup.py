"""The shipped examples (the top-level rules/ and configs/ folders) go into the package as
fuzzycloth/shipped/rules and fuzzycloth/shipped/configs at build time, with the same layout,
so git keeps one copy and an installed fuzzycloth finds them by name (fuzzycloth/examples.py)."""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
SHIPPED = ("rules", "configs")


class build_py_with_examples(build_py):
    def run(self):
        super().run()
        target = Path(self.build_lib) / "fuzzycloth" / "shipped"
        for folder in SHIPPED:
            src = HERE / folder
            if not src.is_dir():  # building from an sdist made without them would lose the examples
                raise SystemExit(f"setup.py: {src} is missing; the package ships its {folder}/ folder")
            dst = target / folder
            if dst.exists():
                shutil.rmtree(dst)
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.pyc", "__pycache__", ".*"))


setup(cmdclass={"build_py": build_py_with_examples})
