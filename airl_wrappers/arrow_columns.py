"""What the readers of other libraries' data share: optional imports and Arrow columns.

pyarrow is imported only when an Arrow column is read, so the package runs without it.
"""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np

from airl_wrappers.errors import DemonstrationsError

NO_DICT = "Dict/Tuple observation or action spaces are not supported; flatten them first"


def optional_module(module: str, what: str) -> Any:
    """``module``, imported; a clear error naming the install when it is missing."""
    try:
        return importlib.import_module(module)
    except ImportError:
        name = module.split(".")[0]
        raise DemonstrationsError(f"reading {what} needs {name}: pip install {name}") from None


def arrow_to_numpy(arr: Any, what: str) -> np.ndarray:
    """Nested Arrow lists (variable or fixed size, not ragged) -> one numeric ndarray."""
    import pyarrow.types as pat

    shape = [len(arr)]
    while True:
        if arr.null_count:
            raise DemonstrationsError(f"{what} contains missing (null) values")
        if pat.is_fixed_size_list(arr.type):
            shape.append(arr.type.list_size)
        elif pat.is_list(arr.type) or pat.is_large_list(arr.type):
            lengths = arr.value_lengths().to_numpy(zero_copy_only=False)
            if len(lengths) and np.any(lengths != lengths[0]):
                raise DemonstrationsError(f"{what} is ragged (rows of different lengths)")
            shape.append(int(lengths[0]) if len(lengths) else 0)
        else:
            break
        arr = arr.flatten()
    if pat.is_struct(arr.type):
        raise DemonstrationsError(f"{what} holds structs: {NO_DICT}")
    if not (pat.is_integer(arr.type) or pat.is_floating(arr.type) or pat.is_boolean(arr.type)):
        raise DemonstrationsError(f"{what} has Arrow type {arr.type}, not numbers")
    return np.asarray(arr.to_numpy(zero_copy_only=False)).reshape(shape)
