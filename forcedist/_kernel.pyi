from typing import Any

def certify(A: Any, b: Any, c: Any, P: Any, x: Any, y: Any, zero: int, nonneg: int,
            soc: tuple[int, ...]) -> tuple[float, float, float, float, float] | None: ...
def verify(V: Any, q: Any, wrench: Any, mus: Any, kind: int, scale: float, directions: Any,
           floor: float, limits: Any) -> tuple[float, float, float, float, float | None,
                                               float, float, float]: ...
