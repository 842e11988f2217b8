"""The exceptions furniplan raises on purpose.

Every message says what is wrong, where (file or part) and what to do. The CLI
prints them without a traceback.
"""

from __future__ import annotations


class FurniplanError(Exception):
    """Base of every error furniplan raises on purpose."""


class BlueprintError(FurniplanError):
    """The input files cannot be turned into an assembly."""


class ConfigError(FurniplanError):
    """An option or setting has a value furniplan cannot use."""


class OutputError(ConfigError):
    """An output cannot be written where asked (a full disk, a folder not writable);
    the message names the path, and the folder still holds what it held before."""


class NoPlanPossible(FurniplanError):
    """Proven: no plan exists under the current rules and motions.

    ``reason`` is a one-line summary; ``details`` holds per-part explanations
    (for example which parts block a part along which direction); ``part`` names
    the part the refusal is about, when it is about one.
    """

    def __init__(self, reason: str, details: tuple[str, ...] = (), part: str | None = None) -> None:
        self.reason = reason
        self.details = details
        self.part = part
        super().__init__(reason if not details else reason + "\n" + "\n".join(details))


class PlanningTimeout(FurniplanError):
    """No plan was found within the time limit or sampling budget; impossibility is not proven.

    ``phase`` names the work under way when time ran out and ``tried`` what was
    done before ("" when unknown); ``part`` the part it is about, when it is one.
    """

    def __init__(
        self, message: str, phase: str = "", tried: str = "", part: str | None = None
    ) -> None:
        self.phase = phase
        self.tried = tried
        self.part = part
        super().__init__(message)


class BudgetExhausted(PlanningTimeout):
    """Every branch of the search was cut, but some only because a sampled search
    (an arm's joint-space path, a part's removal path) ran out of its budget
    (counted in checks, so the answer is the same on any machine): no plan found,
    impossibility not proven (exit 3).

    ``held``: when the parts left at the search's end were each shown caught by the
    others (no small motion of one frees it), what holds them: more budget will not
    help ("" otherwise).
    """

    held: str = ""
