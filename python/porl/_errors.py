"""The exceptions and warnings of porl."""

from __future__ import annotations


class PorlError(Exception):
    """An error of porl: a problem in a ``.dom`` file, or a stage that could
    not finish (a state limit, a solver that did not converge, ...).

    ``str(error)`` is the diagnostic exactly as ``porl`` draws it on the
    command line (without colours): the file, the line with the problem
    underlined, and the help.

    Attributes:
        diagnostic: the rendered diagnostic.
        code: the first ``porl::`` code (``"porl::unknown_variable"``), or
            ``None`` for a problem without one.
        codes: every ``porl::`` code in the diagnostic, in order: a file with
            three problems has three.
    """

    diagnostic: str
    code: str | None
    codes: list[str]

    def __init__(self, diagnostic: str, codes: list[str] | None = None) -> None:
        super().__init__(diagnostic)
        self.diagnostic = diagnostic
        self.codes = list(codes or [])
        self.code = self.codes[0] if self.codes else None

    def __str__(self) -> str:
        return self.diagnostic

    def __reduce__(self):  # picklable, as exceptions of worker processes must be
        return (type(self), (self.diagnostic, self.codes))


class ModelTooLarge(PorlError):
    """``env.unwrapped.P`` was asked of a domain whose table would be too
    large: more state-action pairs than ``env.unwrapped.P_limit``."""

    def __init__(self, states: int, actions: int, limit: int) -> None:
        self.states, self.actions, self.limit = states, actions, limit
        message = (
            f"porl::state_limit\n\n  × P would hold {states:,} states × {actions} actions = "
            f"{states * actions:,} state-action pairs, more than P_limit = {limit:,}\n"
            "  help: raise `env.unwrapped.P_limit` (Python needs about 200 bytes per outcome),\n"
            "        or read the exact model as arrays with `porl export --format npz`"
        )
        super().__init__(message, ["porl::state_limit"])

    def __reduce__(self):
        return (type(self), (self.states, self.actions, self.limit))


class PorlWarning(UserWarning):
    """A warning of porl's front end about a ``.dom`` file (for example
    ``porl::checks_skipped`` on a domain too large for the state checks).
    The message is the rendered diagnostic."""
