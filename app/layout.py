"""Where every view goes: the one place the app's panels are listed.

Above the modes stay the readouts and the live efforts; then the modes, each a tab with its
own sub-tabs; below them the command log.  A sub-tab is a view class (its ``title`` and
``icon`` name the tab) or a :class:`Tab` of several views.  Adding a panel is one module
in :mod:`app.views` and one entry here.
"""

from __future__ import annotations

from dataclasses import dataclass

import viser

from .views.accuracy import AccuracyView
from .views.actuators import ActuatorsView
from .views.base import Context, View
from .views.channel import ChannelView
from .views.construction import ConstructionView
from .views.design import DesignView
from .views.dynamics import DynamicsView
from .views.efforts import EffortsView
from .views.figures import FiguresView
from .views.file import FileView
from .views.geometry import GeometryView
from .views.help import HelpView
from .views.log import LogView
from .views.picture import AnimationView, PictureView
from .views.pose import PoseView
from .views.readouts import ReadoutsView
from .views.replay import ReplayView
from .views.scene import SceneView
from .views.share import ShareView
from .views.simcharts import SimulationChartsView
from .views.simulate import SimulateView
from .views.simwatch import SimulationWatchView
from .views.stiffness import StiffnessReadoutView, StiffnessView
from .views.stiffness_map import StiffnessMapView
from .views.sweep import SweepView
from .views.synthesis import SynthesisView
from .views.tolerance import ToleranceView
from .views.tool import ToolView
from .views.trajectory import TrajectoryView
from .views.workspace import WorkspaceView, YawRangeView


@dataclass(frozen=True)
class Tab:
    """A sub-tab holding several views, one under the other."""

    title: str
    icon: object
    views: tuple[type[View], ...]


@dataclass(frozen=True)
class Mode:
    """A mode: a top-level tab with its sub-tabs."""

    title: str
    icon: object
    tabs: tuple


SCENE = (SceneView,)
ABOVE = (ReadoutsView, EffortsView, StiffnessReadoutView)
MODES = (
    Mode(
        "Explore",
        viser.Icon.ARROWS_MOVE,
        (
            PoseView,
            ActuatorsView,
            Tab("Construction", viser.Icon.TOOLS, (ConstructionView, GeometryView)),
            ToolView,
        ),
    ),
    Mode(
        "Analyse",
        viser.Icon.CHART_LINE,
        (
            Tab(
                "Workspace",
                viser.Icon.BOX,
                (WorkspaceView, StiffnessMapView, AccuracyView, YawRangeView, FiguresView),
            ),
            DynamicsView,
            StiffnessView,
            SweepView,
            ToleranceView,
        ),
    ),
    Mode(
        "Simulate",
        viser.Icon.ROBOT,
        (SimulateView, Tab("Watch", viser.Icon.EYE, (SimulationWatchView, SimulationChartsView))),
    ),
    Mode("Design", viser.Icon.TOPOLOGY_STAR_RING, (SynthesisView, DesignView)),
    Mode(
        "Data",
        viser.Icon.DATABASE,
        (
            FileView,
            ReplayView,
            TrajectoryView,
            Tab("Picture", viser.Icon.PHOTO, (PictureView, AnimationView)),
        ),
    ),
    Mode("Help", viser.Icon.HELP, (HelpView,)),
)
BELOW = (ShareView, LogView, ChannelView)


def build(ctx: Context) -> dict[type[View], View]:
    """Build every view of a session in its place; returns them by class."""
    gui = ctx.surface.gui
    gui.configure_theme(control_width="large", dark_mode=False)
    views: dict[type[View], View] = {}

    def make(cls: type[View]) -> None:
        views[cls] = cls(ctx)

    for cls in SCENE + ABOVE:
        make(cls)
    modes = gui.add_tab_group()
    for mode in MODES:
        with modes.add_tab(mode.title, mode.icon):
            tabs = gui.add_tab_group()
            for entry in mode.tabs:
                tab = entry if isinstance(entry, Tab) else Tab(entry.title, entry.icon, (entry,))
                with tabs.add_tab(tab.title, tab.icon):
                    for cls in tab.views:
                        make(cls)
    for cls in BELOW:
        make(cls)
    return views
