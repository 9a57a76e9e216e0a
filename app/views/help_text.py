"""The guide shown in the Help tab."""

GUIDE = """
### hybridpm

A 6-DOF parallel manipulator with **hybrid actuation**: three rotary motors drive the
inner legs 1, 3, 5 and three pistons drive the outer legs 2, 4, 6 (thesis of Bayram, 2003).

**Pose**: `x`, `y`, `z` (mm) of the platform centre and `roll`, `pitch`, `yaw`
(degrees) with R = Rz(yaw) Ry(pitch) Rx(roll). Drag a slider or type in its box: the
inverse kinematics runs at once and the **Input parameters** show the motor angles
(`Motors`, 1-3) and piston lengths (`Pistons`, 1-3). A leg drawn **red** has an actuator or a joint outside its limits; the
status line says which.

**Keyboard** (no box focused): arrows nudge x (left, right) and y (up, down); with Shift z
(up, down) and yaw (left, right); with Ctrl roll (left, right) and pitch (up, down), by the
*Key step* under the pose sliders. Space starts or stops the demonstration, Escape stops any
motion.

**Construction**: inner and outer radius of the leg anchors and the maximum piston stroke
(mm). The outer radius must exceed the inner one; a rejected value is put back. *Open design
file* applies a JSON design file (a built machine's leg geometry included, shown as a table),
*Save design file* downloads the design; on a leg geometry a radius change resets it unless
*Keep leg geometry* is ticked.

**Tool**: a tool centre point and orientation on the platform and a pivot point; with a tool
set the pose sliders are the tool's command and roll, pitch, yaw turn about the pivot.

**Analysis**: *Demonstration* moves the platform smoothly through random reachable poses;
untick it or double-click the 3D view to stop. *Reset position* puts the platform at
(0, 0, stroke) with no rotation.

**File**: tick *Sample data* to record every pose change (by hand or by the
demonstration), then *Save* downloads an `.ikd` text file: time (s), x, y, z (mm),
roll, pitch, yaw (deg), Motor 1-3 (deg), Piston 1-3 (mm). *Clear data* empties the memory.
At most 1,000,000 samples are held; recording stops there and says so.

**Actuators**: sliders for the six inputs. Moving one runs the forward kinematics along
the way from the current pose (path tracking); the platform and the pose sliders follow. A
target behind a singularity or a limit is refused: the platform stays and the slider comes
back. *Show assembly modes* draws the other platforms that the same inputs allow.

**Singularity and conditioning** (under the readouts): the singularity class in the thesis's
naming (first kind: J_x singular, the platform moves with locked actuators; second kind: J_q
singular, a motor leg along its radial axis) and the inverse condition number (1 is best).

**Sweep**: move one or more actuators over a range (the thesis's cases 4.2.1 to 4.2.5 or your
own) and plot the platform position and orientation, by path tracking and by Newton.

**Replay**: open an `.ikd` file (up to 50 MB) and play it back with the time slider; its
design and tool frame are applied.

**Trajectory**: open a trajectory CSV (`time_s,x_mm,...,yaw_deg`): it is checked against the
limits and singularities, can be played on the mechanism, and *Export setpoints* downloads
the actuator setpoints of it, of the recording or of the Replay file at a chosen rate.

**Dynamics**: mass properties and a motion give the motor torques and piston forces over
time; the efforts that hold the platform show live under the readouts.

**Stiffness**: the weakest stiffness and the deflection under the Dynamics load show under
the efforts; the *Stiffness* tab sets the actuator stiffnesses and draws the compliance
ellipsoid; *Stiffness map* (Workspace tab) colours the workspace's slice by stiffness.

**Simulate**: in *Run*, choose a motion (a trajectory spec such as `circle:200:2`, the
recording or the Replay file) and a controller, then *Run*: the machine's MuJoCo model tracks
it with the load of the Dynamics tab. *Watch* plays the run back (real time or slowed): the
platform is the simulated one, the translucent one is commanded; the charts show the tracking
error and the efforts with saturations shaded. *Export MuJoCo model* downloads the model.

**Synthesis**: CASSoM structural synthesis from the DOF of the workspace and of the
mechanism and the platforms used.

**Optimise**: open a task file (JSON, see docs/optimize.md) or build a task from the
recording and a box about the current pose, then *Run*: the Pareto front of the chosen
objectives appears as a chart; pick a design and *Apply to the construction* to see the task
replayed on it, ending at its worst pose. One optimisation runs at a time on a server; *Cancel*
keeps the front found so far.

**Tolerances**: the pose error of machines built within given tolerances over the recording
or a box about the current pose: its 95th percentile, the worst case and which tolerance
matters most.

**Picture** (Data mode): *Save picture* downloads the 3D view as a PNG of the size asked;
*Save animation* a GIF of the demonstration, the replay or the simulation.

**Share** (below the modes): *Copy link* copies an address that opens this construction,
pose, tool frame, mode and tab in a new tab; the *Share code* holds the same state.

**Workspace**: the reachable positions at the current orientation, with their volume, the
accuracy ellipsoid at the platform and the yaw range; *Save surface (STL)* downloads the
workspace's surface (in mm) for a CAD tool.

**3D view**: drag to orbit, scroll to zoom, right-drag to pan. The motors sit on the
first axes of the U-joints of the inner legs (radial in the thesis design); a piston's rod
slides out of its housing. With a tool set, its frame and a pink ball at the pivot ride on
the platform.
"""
