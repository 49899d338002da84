"""A dask worker preload (`dask worker --preload THIS_FILE`): the worker process cannot open, list
or stat-by-open anything under the folder named by FUZZYCLOTH_TEST_BLOCKED, as if that folder did
not exist on its machine. Python's audit hooks see every open() (builtins, io, os, numpy's
np.load and np.memmap go through them) and every listing of a folder."""
import os
import sys

BLOCKED = os.path.realpath(os.environ["FUZZYCLOTH_TEST_BLOCKED"])
EVENTS = {"open", "os.listdir", "os.scandir", "glob.glob", "shutil.copyfile", "os.rename", "os.remove",
          "os.mkdir", "os.chmod"}


def _inside(path) -> bool:
    if isinstance(path, int) or path is None:
        return False
    try:
        p = os.path.realpath(os.fsdecode(path))
    except (TypeError, ValueError):
        return False
    return p == BLOCKED or p.startswith(BLOCKED + os.sep)


def _hook(event, args):
    if event in EVENTS and args and _inside(args[0]):
        raise PermissionError(f"{args[0]}: this worker has no access to the study folder")


sys.addaudithook(_hook)


def dask_setup(worker):  # the preload entry point dask calls; the hook is already installed
    pass
