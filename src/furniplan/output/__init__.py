"""What a plan shows: the replay page, the figures, the terminal summary, and files
written atomically as one set."""

# The package's names, each imported from its module on first use (PEP 562).
from furniplan.lazy_names import lazy_names  # noqa: E402

_LAZY = {
    "part_colours": "furniplan.output.colours",
    "FIGURE_NAMES": "furniplan.output.figure_worker",
    "FigureWorker": "furniplan.output.figure_worker",
    "figure_makers": "furniplan.output.figure_worker",
    "exploded_figure": "furniplan.output.figures",
    "storyboard_figure": "furniplan.output.figures",
    "write_exploded_png": "furniplan.output.figures",
    "write_storyboard_png": "furniplan.output.figures",
    "EXPORTS": "furniplan.output.file_set",
    "OUTPUTS": "furniplan.output.file_set",
    "manifest": "furniplan.output.file_set",
    "write_set": "furniplan.output.file_set",
    "write_atomic": "furniplan.output.files",
    "replay_html": "furniplan.output.html",
    "print_summary": "furniplan.output.summary",
    "summary_dict": "furniplan.output.summary",
    "part_poses_at": "furniplan.output.timeline",
    "step_spans": "furniplan.output.timeline",
    "placing_tool_pose": "furniplan.output.tool_meshes",
    "tool_mesh": "furniplan.output.tool_meshes",
    "arm_views": "furniplan.output.workcell_view",
    "plan_tool": "furniplan.output.workcell_view",
}
__getattr__, __dir__ = lazy_names(__name__, _LAZY)
__all__ = sorted(_LAZY)
