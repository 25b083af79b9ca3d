"""The forcedist exception hierarchy: the ground floor of the package.

Every error forcedist raises derives from :class:`ForcedistError`.  Errors in
what the caller gave (a stance, a method name, an option) also derive from
:class:`ValueError`, so ``except ValueError`` keeps working for callers that
do not know this package.  An infeasible stance is *not* an error: it is an
answer, reported through :attr:`forcedist.Solution.status`.
"""

from __future__ import annotations

from collections.abc import Iterable


class ForcedistError(Exception):
    """Base class of every exception raised by forcedist."""


class InputError(ForcedistError, ValueError):
    """Something the caller passed in is invalid."""


class StanceError(InputError):
    """A stance (or stance file) is invalid.

    Parameters
    ----------
    message
        What is wrong and, where possible, how to fix it.
    contact
        Index of the offending contact, or ``None`` when the error concerns
        the stance as a whole.
    """

    def __init__(self, message: str, contact: int | None = None) -> None:
        self.contact = contact
        if contact is not None:
            message = f"contact {contact}: {message}"
        super().__init__(message)


class StanceFormatError(StanceError):
    """A stance file cannot be parsed (malformed JSON, unknown or missing keys)."""


class GeometryError(StanceError):
    """The contacts' geometry does not allow the requested method.

    Raised, for example, by methods that need three non-collinear contacts or
    a wrench with a non-zero force part (the W frame of the paper).
    """


class NoBodyError(StanceError):
    """A stance given by a wrench alone has no centre of mass to move: no support region."""

    def __init__(self) -> None:
        super().__init__(
            "the stance gives a wrench but no body: a support region moves the body's centre "
            "of mass, so give the stance a 'body' block (mass, com, inertia, accelerations) "
            "instead of 'wrench'"
        )


class UnknownNameError(InputError):
    """An unknown method, solver, friction model or robot name.

    Parameters
    ----------
    kind
        What was looked up (``"method"``, ``"solver"`` ...).
    name
        The name that was not found.
    valid
        The names that would have been accepted; listed in the message.
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        plural = kind[:-1] + "ies" if kind.endswith("y") else kind + "s"
        super().__init__(
            f"unknown {kind} {name!r}; valid {plural}: {', '.join(self.valid) or '(none)'}"
        )


class UnknownMethodError(UnknownNameError):
    """An unknown formulation name."""

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        super().__init__("method", name, valid)


class UnknownSolverError(UnknownNameError):
    """An unknown solver route name."""

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        super().__init__("solver", name, valid)


class UnknownFrictionError(UnknownNameError):
    """An unknown friction model name."""

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        super().__init__("friction model", name, valid)


class OptionError(InputError):
    """An option given to a method is unknown or has a bad value."""


class SolverError(ForcedistError):
    """A solver back-end failed; the back-end's own message is kept."""

    def __init__(self, solver: str, message: str) -> None:
        self.solver = solver
        super().__init__(f"solver {solver}: {message}")


class SolverNotInstalledError(SolverError, InputError):
    """A solver route whose back-end is not installed (the message says how to install it)."""


class CapabilityError(InputError):
    """A solver route asked to solve a problem class it cannot take (e.g. quadprog and an LP)."""

    def __init__(self, solver: str, problem_class: str, capable: Iterable[str]) -> None:
        self.solver = solver
        self.problem_class = problem_class
        self.capable = sorted(capable)
        super().__init__(
            f"solver {solver!r} cannot solve {problem_class} problems; "
            f"solvers that can: {', '.join(self.capable) or '(none installed)'}"
        )
