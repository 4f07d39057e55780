"""Command line: `python -m mjx_quad.train policy=highly_structured seeds=5 total_steps=3e5`.

The command is `mjx_quad.run.train_command.main`; `python -m mjx_quad.train --help` lists every
setting.
"""

import sys

from mjx_quad.run.train_command import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
