"""The guide shown in the Help tab."""

GUIDE = """
### hybridpm

A 6-DOF parallel manipulator with **hybrid actuation**: three rotary motors drive the
inner legs 1, 3, 5 and three pistons drive the outer legs 2, 4, 6 (thesis of Bayram, 2003).

**Pose**: `x`, `y`, `z` (mm) of the platform centre and `roll`, `pitch`, `yaw`
(degrees) with R = Rz(yaw) Ry(pitch) Rx(roll). Drag a slider or type in its box: the
inverse kinematics runs at once and the **Input parameters** show the motor angles and
piston lengths. A leg drawn **red** has an actuator or a joint outside its limits; the
status line says which.

**Construction**: inner and outer radius of the leg anchors and the maximum piston stroke
(mm). The outer radius must exceed the inner one; a rejected value is put back.

**Analysis**: *Demonstration* moves the platform smoothly through random reachable poses;
untick it or double-click the 3D view to stop. *Reset position* puts the platform at
(0, 0, stroke) with no rotation.

**File**: tick *Sample data* to record every pose change (by hand or by the
demonstration), then *Save* downloads an `.ikd` text file: time (s), x, y, z (mm),
roll, pitch, yaw (deg), Motor 1-3 (deg), Piston 1-3 (mm). *Clear data* empties the memory.
At most 1,000,000 samples are held; recording stops there and says so.

**3D view**: drag to orbit, scroll to zoom, right-drag to pan. The motors sit on the
radial first axes of the U-joints of the inner legs; a piston's rod slides out of its
housing.
"""
