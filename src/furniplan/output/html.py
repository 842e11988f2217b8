"""``replay_html``: the plan as one self-contained, offline 3D replay page.

``io.plan_outputs`` writes it, with the id of the plan.json it goes with.
"""

from __future__ import annotations

import html
import json

from furniplan.geometry.assembly import Assembly
from furniplan.output.replay_data import FPS, replay_data
from furniplan.output.replay_page import CSS, JS, PAGE
from furniplan.plan import Plan


def replay_html(plan: Plan, assembly: Assembly, *, plan_id: str, fps: float = FPS) -> str:
    """The page's text: data, script and styles inline; it loads nothing else.

    plan_id: the id of the plan.json written with it, shown on the page.
    """
    data = json.dumps(replay_data(plan, assembly, fps), separators=(",", ":"))
    # Inside <script>, only "</" could end the element early.
    data = data.replace("</", "<\\/")
    if plan.status == "planned":
        arms = _arms_label(plan) if plan.steps else "sequence only, no arms"
        sub = f"{len(plan.disassembly.removal_order) if plan.disassembly else 0} parts · {arms}"
        noplan = ""
    else:
        sub = "no plan"
        noplan = f'<div id="noplan"><b>No Plan Possible</b>\n{html.escape(plan.reason)}</div>'
    fills = {
        "__CSS__": CSS,
        "__JS__": JS,
        "__TITLE__": html.escape(plan.assembly),
        "__SUBTITLE__": html.escape(sub),
        "__NOPLAN__": noplan,
        "__PLANID__": html.escape(plan_id),
    }
    page = PAGE
    for key, value in fills.items():
        page = page.replace(key, value)
    # The data goes in last so that no slot name inside it is ever replaced.
    return page.replace("__DATA__", data)


def _arms_label(plan: Plan) -> str:
    """ "two UR5 arms", or each arm's model when they differ ("arm A UR10e, arm B UR5")."""
    models = {a: plan.model_of(a).upper() for a in plan.T_world_base}
    if len(set(models.values())) <= 1:
        return f"two {plan.arm_model.upper()} arms"
    return ", ".join(f"arm {a} {m}" for a, m in models.items())
