"""Contacts found sample by sample, merged into one ``Collision`` per spell of a pair."""

from __future__ import annotations

from furniplan.sim.mjcf import Entity
from furniplan.sim.report import Collision


def pair_key(a: Entity, b: Entity) -> tuple[str, str]:
    """The two bodies' labels, in order: one key for the pair either way round."""
    la, lb = a.label, b.label
    return (la, lb) if la <= lb else (lb, la)


class ContactLog:
    """Merges a pair's contact over consecutive samples into one ``Collision``."""

    def __init__(self) -> None:
        self.open: dict[tuple[str, str], dict] = {}
        self.done: list[Collision] = []

    def add(self, key, when: tuple[int, float, int | None], depth: float, pos, shapes=()) -> None:
        """A contact of the pair ``key`` at ``when``: (the sample's index, its time, the
        plan's step then); ``shapes``: the arms' shapes that meet in it."""
        sample, t, step = when
        rec = self.open.get(key)
        if rec is not None and rec["last"] >= sample - 1:
            rec["last"], rec["end"] = sample, t
            if depth > rec["depth"]:
                rec.update(depth=depth, time=t, pos=pos, shapes=shapes)
            return
        if rec is not None:
            self._close(key)
        self.open[key] = dict(
            first=sample, last=sample, start=t, end=t, step=step, depth=depth, time=t, pos=pos,
            shapes=shapes,
        )  # fmt: skip

    def _close(self, key) -> None:
        r = self.open.pop(key)
        self.done.append(
            Collision(
                key[0],
                key[1],
                r["step"],
                r["start"],
                r["end"],
                r["depth"],
                r["time"],
                (float(r["pos"][0]), float(r["pos"][1]), float(r["pos"][2])),
                tuple(r["shapes"]),
            )
        )

    def finish(self) -> tuple[Collision, ...]:
        for key in list(self.open):
            self._close(key)
        return tuple(sorted(self.done, key=lambda c: (c.start_s, c.body_a, c.body_b)))
