"""The explorers' one experiment lock (the paper's D*A*P* explorer and any model's).

Examples
--------
>>> from symhyd.explore.lock import EXPERIMENT_LOCK
>>> with EXPERIMENT_LOCK:
...     pass
"""

from __future__ import annotations

import threading

__all__ = ["EXPERIMENT_LOCK"]

#: One experiment at a time in this process: the server answers requests in threads, and
#: the compiled experiment is not documented as thread-safe.
EXPERIMENT_LOCK = threading.Lock()
