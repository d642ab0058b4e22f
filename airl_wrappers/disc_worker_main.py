"""Entry point of `airl_wrappers.disc_worker`'s child process:
``python -m airl_wrappers.disc_worker_main``.

A module of its own, which the package never imports, so that running it as ``__main__`` does
not shadow a module the package has already imported.
"""

import os
import sys

from airl_wrappers.disc_worker import serve

if __name__ == "__main__":
    # Only pickles go to the parent: anything printed goes to stderr instead.
    outbox = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    serve(sys.stdin.buffer, outbox)
