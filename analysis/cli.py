"""The console scripts of `pip install .` (pyproject.toml's [project.scripts]): gcturb-<command>
runs `python3 -m analysis.<command>` (underscores become hyphens: gcturb-angular-momentum),
gcturb-snapshot runs analysis/snapshot.py, and gcturb-analysis lists the commands."""

import importlib
import sys

import analysis


def _entry(name):
    def run():
        from analysis import common
        sys.exit(common.run_command(importlib.import_module("analysis." + name).main))
    run.__name__ = name
    run.__doc__ = "gcturb-%s: python3 -m analysis.%s" % (name.replace("_", "-"), name)
    return run


for _name, _ in analysis.COMMANDS:
    globals()[_name] = _entry(_name)


def snapshot():
    """gcturb-snapshot: analysis/snapshot.py (the header and blocks of a snapshot)."""
    from analysis import snapshot as s
    sys.exit(s.main(sys.argv))


def listing():
    """gcturb-analysis: the list of `python3 -m analysis`."""
    print(analysis.__doc__)
    return 0
