"""Typed readers of fields in a parsed TOML document (nested dicts and lists) that raise an error
naming the source and the field's path ("rotors[2].kf_n_s2"); `sitl` and `autopilot` each
subclass it with their own error type, number checks and schema."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Iterator, Mapping, NoReturn

import numpy as np

UNIT_VECTOR_TOLERANCE = 1e-3   # accepted |norm - 1| of a written unit vector before it is renormalised


def frozen(array: np.ndarray) -> np.ndarray:
    """array, made read-only (returned for chaining)."""
    array.setflags(write=False)
    return array


def read_toml_file(path: Path, error_type: type[Exception]) -> dict:
    """The parsed document at path; error_type naming the path if it is not valid TOML or cannot
    be read."""
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except tomllib.TOMLDecodeError as exc:
        raise error_type(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise error_type(f"{path}: cannot be read: {exc}") from None


class TomlFieldReader:
    """Field access by key within a context path; every problem raises `error_type`.

    Subclasses set `error_type` and `table_type` (what counts as a table) and define
    `_as_number(value, field, positive, non_negative) -> float`, which checks one number."""

    error_type: type[Exception] = ValueError
    table_type: type = Mapping

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, field: str, problem: str) -> NoReturn:
        where = f"field '{field}'" if field else "top level"
        raise self.error_type(f"{self.source}: {where}: {problem}")

    @staticmethod
    def _path(ctx: str, key: str) -> str:
        return f"{ctx}.{key}" if ctx else key

    def _get(self, table: Mapping, key: str, ctx: str) -> Any:
        if key not in table:
            self.fail(self._path(ctx, key), "missing")
        return table[key]

    def _as_number(self, value: Any, field: str, positive: bool = False,
                   non_negative: bool = False) -> float:
        raise NotImplementedError

    def document(self, data: Any, allowed: set[str]) -> Mapping:
        """data itself, checked to be a table holding only the top-level keys `allowed`."""
        if not isinstance(data, self.table_type):
            self.fail("", f"must be a table, got {type(data).__name__}")
        self.no_unknown_keys(data, allowed, "")
        return data

    def choice(self, table: Mapping, key: str, ctx: str, choices: tuple[str, ...]) -> str:
        """The non-empty string at key, which must be one of `choices`."""
        value = self.string(table, key, ctx)
        if value not in choices:
            self.fail(self._path(ctx, key), f"{value!r} is not one of {', '.join(choices)}")
        return value

    def no_unknown_keys(self, table: Mapping, allowed: set[str], ctx: str) -> None:
        for key in table:
            if key not in allowed:
                self.fail(self._path(ctx, key), f"unknown field (allowed: {', '.join(sorted(allowed))})")

    def table(self, data: Mapping, key: str, ctx: str, required: bool = True) -> Mapping:
        if key not in data and not required:
            return {}
        value = self._get(data, key, ctx)
        if not isinstance(value, self.table_type):
            self.fail(self._path(ctx, key), f"must be a table, got {type(value).__name__}")
        return value

    def array_of_tables(self, data: Mapping, key: str, required: bool) -> list:
        if key not in data and not required:
            return []
        value = self._get(data, key, "")
        if not isinstance(value, list) or not all(isinstance(v, self.table_type) for v in value):
            self.fail(key, f"must be an array of tables ([[{key}]] sections)")
        return value

    def rows_with_defaults(self, data: Mapping, key: str, defaults_key: str, row_keys: set[str],
                           defaultable_keys: set[str]) -> Iterator[tuple[str, dict]]:
        """The required, non-empty array of tables `key` ([[rotors]]), each row checked against
        row_keys and merged over the optional table `defaults_key` ([rotor_defaults], which may
        hold only defaultable_keys): yields (context path "key[i]", merged row), checking each row
        as it is reached, so problems surface in file order."""
        defaults = self.table(data, defaults_key, "", required=False)
        self.no_unknown_keys(defaults, defaultable_keys, defaults_key)
        rows = self.array_of_tables(data, key, required=True)
        if not rows:
            self.fail(key, f"needs at least one {key.removesuffix('s')}")
        for i, own in enumerate(rows):
            ctx = f"{key}[{i}]"
            self.no_unknown_keys(own, row_keys, ctx)
            yield ctx, {**defaults, **own}

    def string(self, table: Mapping, key: str, ctx: str) -> str:
        value = self._get(table, key, ctx)
        if not isinstance(value, str) or not value.strip():
            self.fail(self._path(ctx, key), f"must be a non-empty string, got {value!r}")
        return value

    def integer(self, table: Mapping, key: str, ctx: str) -> int:
        value = self._get(table, key, ctx)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(self._path(ctx, key), f"must be an integer, got {value!r}")
        return value

    def number(self, table: Mapping, key: str, ctx: str, positive: bool = False,
               non_negative: bool = False, missing: float | None = None) -> float:
        """The number at key; `missing` (if given) when the key is absent."""
        if missing is not None and key not in table:
            return missing
        return self._as_number(self._get(table, key, ctx), self._path(ctx, key), positive, non_negative)

    def vector(self, table: Mapping, key: str, ctx: str, length: int = 3,
               non_negative: bool = False) -> np.ndarray:
        """A read-only float64 array of `length` numbers."""
        field = self._path(ctx, key)
        value = self._get(table, key, ctx)
        if not isinstance(value, list) or len(value) != length:
            self.fail(field, f"must be a list of {length} numbers, got {value!r}")
        numbers = [self._as_number(v, field, non_negative=non_negative) for v in value]
        return frozen(np.array(numbers, dtype=np.float64))

    def unit_vector(self, table: Mapping, key: str, ctx: str) -> np.ndarray:
        """A read-only unit 3-vector: the written one within UNIT_VECTOR_TOLERANCE of norm 1,
        renormalised."""
        vector = np.array(self.vector(table, key, ctx, 3))
        norm = float(np.linalg.norm(vector))
        if abs(norm - 1.0) > UNIT_VECTOR_TOLERANCE:
            self.fail(self._path(ctx, key), f"must be a unit vector, has norm {norm:.6g}")
        return frozen(vector / norm)
