"""Control laws, one per module, each implementing :class:`controller.laws.law.ControlLaw`.

:data:`LAWS` names the paper's four: IDC (:mod:`.computed_torque`), RIDC (:mod:`.ridc`),
DSTC (:mod:`.dstc`) and NSC (:mod:`.nsc`). Their gains and presets are in
:mod:`.gains`; what they share around their equations (gains and presets, estimates,
the common keys of ``describe()``, RIDC's and DSTC's observer front end) is
:mod:`.preset_law`; the other shared pieces are :mod:`.velocity` (the baselines' backward
difference), :mod:`.disturbance_observer` (RIDC, DSTC), :mod:`.nonsmooth_observer`
(NSC), :mod:`.nonsmooth` (sig, clipping) and :mod:`.delayed_torque` (which torque the
observers integrate).
"""

from controller.laws.computed_torque import ComputedTorque
from controller.laws.dstc import Dstc
from controller.laws.nsc import Nsc
from controller.laws.ridc import Ridc

LAWS: dict[str, type] = {"idc": ComputedTorque, "ridc": Ridc, "dstc": Dstc, "nsc": Nsc}
"""The paper's laws by name; each constructs with no arguments (default preset)."""

__all__ = ["LAWS", "ComputedTorque", "Dstc", "Nsc", "Ridc"]
