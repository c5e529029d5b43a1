/* The one table of the FMU's variables.
 *
 * build_fmu.py reads this file to write modelDescription.xml for FMI 2.0 and FMI 3.0; the C glue
 * expands it (X-macro) into the get/set code and the range checks. Edit only here.
 *
 * VAR(vr, type, name, causality, variability, initial, unit, start, min, max, member, description)
 *   type        REAL | INTEGER | BOOLEAN
 *   causality   PARAMETER | CALCULATED | INPUT | OUTPUT | LOCAL | INDEPENDENT
 *   variability FIXED | TUNABLE | CONTINUOUS | DISCRETE
 *   initial     EXACT | CALCULATED | NONE (inputs and the independent variable carry no initial)
 *   min, max    the valid range (inclusive); a set value outside it is refused with an error
 *   member      where the value lives in the instance (see instance.h)
 *   derivative  LOCAL variables named der(...) are the state derivatives, in state order
 * Descriptions must not contain commas or double quotes.
 */

/* independent variable */
VAR(0,   REAL,    "time",                              INDEPENDENT, CONTINUOUS, NONE,       "s",     0.0,       0.0,     0.0,    time,                   "Simulation time; the spider lets go at release.time")

/* spider */
VAR(1,   REAL,    "spider.mass",                       PARAMETER,   FIXED,      EXACT,      "kg",    1.6e-6,    1e-9,    1.0,    p.mass,                 "Spider mass m (1.6 mg in the reference)")
VAR(2,   REAL,    "spider.diameter",                   PARAMETER,   FIXED,      EXACT,      "m",     1.3e-3,    1e-5,    0.1,    p.spiderDiameter,       "Spider characteristic length Ds used for its drag area")
VAR(3,   REAL,    "spider.bodyLength",                 PARAMETER,   FIXED,      EXACT,      "m",     1.75e-3,   1e-5,    0.1,    p.bodyLength,           "Body length BL: the unit for normalised displacement and the settling band (no effect on the dynamics)")
VAR(4,   REAL,    "spider.dragCoefficient",            PARAMETER,   FIXED,      EXACT,      "1",     1.25,      0.0,     100.0,  p.spiderDragCoefficient, "Sphere drag coefficient Cd at Re about 280")

/* radial lines */
VAR(10,  INTEGER, "radial.count",                      PARAMETER,   FIXED,      EXACT,      "",      8,         1,       1000,   p.radialCount,          "Number of radial lines Nr (lumped into two springs of Kr/2 each)")
VAR(11,  REAL,    "radial.E",                          PARAMETER,   FIXED,      EXACT,      "Pa",    4.5e9,     1e6,     1e12,   p.radialE,              "Young's modulus Er of radial silk (paper range 1-10 GPa)")
VAR(12,  REAL,    "radial.diameter",                   PARAMETER,   FIXED,      EXACT,      "m",     1e-6,      1e-8,    1e-3,   p.radialDiameter,       "Diameter dr of one radial line")
VAR(13,  REAL,    "radial.restLength",                 PARAMETER,   FIXED,      EXACT,      "m",     0.03395,   1e-4,    10.0,   p.radialRestLength,     "Radial rest length Lre: distance from the rest point to each radial anchor")
VAR(14,  REAL,    "radial.length",                     PARAMETER,   FIXED,      EXACT,      "m",     0.045,     0.0,     10.0,   p.radialLength,         "Length of one radial line Lr_single (web drag only)")
VAR(15,  REAL,    "radial.stiffnessScale",             PARAMETER,   FIXED,      EXACT,      "1",     1.0,       0.0,     1e4,    p.radialStiffnessScale, "Multiple of the derived radial stiffness Kr (the paper sweeps 0.01x to 100x)")
VAR(16,  REAL,    "radial.xFactor",                    PARAMETER,   FIXED,      EXACT,      "1",     0.08,      0.0,     10.0,   p.radialXFactor,        "Factor kx on the radial x-forces (0.08 in the reference; 1 is consistent)")
VAR(17,  REAL,    "radial.stiffnessAsymmetry",         PARAMETER,   FIXED,      EXACT,      "1",     0.0,       -1.0,    1.0,    p.radialStiffnessAsymmetry, "Asymmetry a of the two radial springs: radial 1 (left) carries (1+a) Kr/2 and radial 2 (1-a) Kr/2 (0 in the reference)")
VAR(18,  REAL,    "radial1.restLengthChange",          PARAMETER,   FIXED,      EXACT,      "m",     0.0,       -1.0,    1.0,    p.radial1RestLengthChange, "Change of the rest length of radial 1 from Lre (negative: taut at the rest point; the anchor stays at -Lre; 0 in the reference)")
VAR(19,  REAL,    "radial2.restLengthChange",          PARAMETER,   FIXED,      EXACT,      "m",     0.0,       -1.0,    1.0,    p.radial2RestLengthChange, "Change of the rest length of radial 2 from Lre (negative: taut at the rest point; the anchor stays at +Lre; 0 in the reference)")

/* capture spiral */
VAR(20,  INTEGER, "capture.segmentsPerRadial",         PARAMETER,   FIXED,      EXACT,      "",      13,        0,       1000,   p.captureSegments,      "Capture-line segments per radial Ncap (web drag only)")
VAR(21,  REAL,    "capture.segmentLength",             PARAMETER,   FIXED,      EXACT,      "m",     6.5e-3,    0.0,     1.0,    p.captureSegmentLength, "Length of one capture segment Lc_single (web drag only)")

/* tension line */
VAR(30,  REAL,    "tension.E",                         PARAMETER,   FIXED,      EXACT,      "Pa",    3.5e9,     1e6,     1e12,   p.tensionE,             "Young's modulus Et of the tension line")
VAR(31,  REAL,    "tension.diameter",                  PARAMETER,   FIXED,      EXACT,      "m",     1e-6,      1e-8,    1e-3,   p.tensionDiameter,      "Diameter dt of the tension line")
VAR(32,  REAL,    "tension.restLength",                PARAMETER,   FIXED,      EXACT,      "m",     0.06,      1e-4,    10.0,   p.tensionRestLength,    "Tension-line rest length Lte: distance from the rest point to its anchor")
VAR(33,  REAL,    "tension.stiffnessScale",            PARAMETER,   FIXED,      EXACT,      "1",     1.0,       0.0,     1e4,    p.tensionStiffnessScale, "Multiple of the derived tension stiffness Kt (0 removes the line)")

/* air and web drag */
VAR(40,  REAL,    "air.viscosity",                     PARAMETER,   FIXED,      EXACT,      "Pa.s",  1.85e-5,   0.0,     1e-2,   p.airViscosity,         "Dynamic viscosity of air mu (web Stokes drag)")
VAR(41,  REAL,    "air.density",                       PARAMETER,   FIXED,      EXACT,      "kg/m3", 1.0,       0.0,     100.0,  p.airDensity,           "Air density rho used for the spider drag Cs")
VAR(42,  REAL,    "web.dragScale",                     PARAMETER,   FIXED,      EXACT,      "1",     1.0,       0.0,     1e4,    p.webDragScale,         "Multiple of the derived web drag coefficient Cw")

/* formulation switches (MODEL.md section 4); all false is the reference formulation */
VAR(50,  BOOLEAN, "formulation.trueTensionDirection",  PARAMETER,   FIXED,      EXACT,      "",      0,         0,       1,      p.trueTensionDirection, "Use the true tension direction cosine (Lte+y)/lt instead of the reference (Lte-y)/lt")
VAR(51,  BOOLEAN, "formulation.dragOpposesVelocity",   PARAMETER,   FIXED,      EXACT,      "",      0,         0,       1,      p.dragOpposesVelocity,  "Drag opposes the velocity vector: -(Cw/2 + Cs|v|)v instead of the reference projection on the radial angles")
VAR(52,  BOOLEAN, "formulation.signedQuadraticDrag",   PARAMETER,   FIXED,      EXACT,      "",      0,         0,       1,      p.signedQuadraticDrag,  "Quadratic drag of the projected formulation carries the sign of the velocity (Cs v|v| not Cs v^2)")

/* release and solver */
VAR(60,  REAL,    "release.x0",                        PARAMETER,   FIXED,      EXACT,      "m",     -4.5e-4,   -1.0,    1.0,    p.x0,                   "Release position x0 (Simulation 1; Simulation 2 is -1.8e-3)")
VAR(61,  REAL,    "release.y0",                        PARAMETER,   FIXED,      EXACT,      "m",     -0.012,    -1.0,    1.0,    p.y0,                   "Release position y0")
VAR(62,  REAL,    "release.time",                      PARAMETER,   FIXED,      EXACT,      "s",     0.0,       -1e9,    1e9,    p.releaseTime,          "Time at which the spider lets go; before it the spider holds still at (x0 y0)")
VAR(63,  REAL,    "solver.tolerance",                  PARAMETER,   FIXED,      EXACT,      "1",     1e-8,      1e-14,   1e-2,   p.tolerance,            "Relative error tolerance of the internal adaptive Runge-Kutta solver (co-simulation)")

/* calculated parameters */
VAR(100, REAL,    "radial.stiffness",                  CALCULATED,  FIXED,      CALCULATED, "N/m",   0.0,       0.0,     0.0,    d.Kr,                   "Kr = radial.stiffnessScale * Nr Er pi dr^2/4 / Lre (all radial lines)")
VAR(101, REAL,    "tension.stiffness",                 CALCULATED,  FIXED,      CALCULATED, "N/m",   0.0,       0.0,     0.0,    d.Kt,                   "Kt = tension.stiffnessScale * Et pi dt^2/4 / Lte")
VAR(102, REAL,    "web.dragCoefficient",               CALCULATED,  FIXED,      CALCULATED, "kg/s",  0.0,       0.0,     0.0,    d.Cw,                   "Cw = web.dragScale * 4 pi mu Nr (Lr_single + Ncap Lc_single)")
VAR(103, REAL,    "spider.quadraticDragCoefficient",   CALCULATED,  FIXED,      CALCULATED, "kg/m",  0.0,       0.0,     0.0,    d.Cs,                   "Cs = Cd rho (pi/4) Ds^2 / 2")

/* inputs for a co-simulation master */
VAR(200, REAL,    "input.force.x",                     INPUT,       CONTINUOUS, NONE,       "N",     0.0,       -10.0,   10.0,   u.forceX,               "External force on the spider along x (prey impact or wind)")
VAR(201, REAL,    "input.force.y",                     INPUT,       CONTINUOUS, NONE,       "N",     0.0,       -10.0,   10.0,   u.forceY,               "External force on the spider along y (prey impact or wind)")
VAR(202, REAL,    "input.tensionRestLengthChange",     INPUT,       CONTINUOUS, NONE,       "m",     0.0,       -1.0,    1.0,    u.tensionRestLengthChange, "Change of the tension-line rest length by the spider (positive pays out line; the anchor stays)")

/* states (outputs) */
VAR(300, REAL,    "position.x",                        OUTPUT,      CONTINUOUS, CALCULATED, "m",     0.0,       0.0,     0.0,    o.x,                    "Spider position x (state)")
VAR(301, REAL,    "velocity.x",                        OUTPUT,      CONTINUOUS, CALCULATED, "m/s",   0.0,       0.0,     0.0,    o.vx,                   "Spider velocity along x (state)")
VAR(302, REAL,    "position.y",                        OUTPUT,      CONTINUOUS, CALCULATED, "m",     0.0,       0.0,     0.0,    o.y,                    "Spider position y; the launch is along +y and the rest point is 0 (state)")
VAR(303, REAL,    "velocity.y",                        OUTPUT,      CONTINUOUS, CALCULATED, "m/s",   0.0,       0.0,     0.0,    o.vy,                   "Spider velocity along y (state)")
VAR(304, REAL,    "energy.dissipated",                 OUTPUT,      CONTINUOUS, CALCULATED, "J",     0.0,       0.0,     0.0,    o.energyDissipated,     "Energy taken out by drag since release (state)")

/* other outputs */
VAR(310, REAL,    "acceleration.x",                    OUTPUT,      CONTINUOUS, CALCULATED, "m/s2",  0.0,       0.0,     0.0,    o.ax,                   "Spider acceleration along x")
VAR(311, REAL,    "acceleration.y",                    OUTPUT,      CONTINUOUS, CALCULATED, "m/s2",  0.0,       0.0,     0.0,    o.ay,                   "Spider acceleration along y")
VAR(320, REAL,    "force.radial1.x",                   OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.radial1X,             "Force of radial 1 (left anchor) on the spider along x as it enters the equation of motion (kx applied)")
VAR(321, REAL,    "force.radial1.y",                   OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.radial1Y,             "Force of radial 1 (left anchor) on the spider along y")
VAR(322, REAL,    "force.radial2.x",                   OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.radial2X,             "Force of radial 2 (right anchor) on the spider along x as it enters the equation of motion (kx applied)")
VAR(323, REAL,    "force.radial2.y",                   OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.radial2Y,             "Force of radial 2 (right anchor) on the spider along y")
VAR(324, REAL,    "force.tension.x",                   OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.tensionX,             "Force of the tension line on the spider along x")
VAR(325, REAL,    "force.tension.y",                   OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.tensionY,             "Force of the tension line on the spider along y")
VAR(326, REAL,    "force.webDrag.x",                   OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.webDragX,             "Web (Stokes) drag on the spider along x")
VAR(327, REAL,    "force.webDrag.y",                   OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.webDragY,             "Web (Stokes) drag on the spider along y")
VAR(328, REAL,    "force.spiderDrag.x",                OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.spiderDragX,          "Quadratic drag of the spider body along x")
VAR(329, REAL,    "force.spiderDrag.y",                OUTPUT,      CONTINUOUS, CALCULATED, "N",     0.0,       0.0,     0.0,    o.spiderDragY,          "Quadratic drag of the spider body along y")
VAR(330, REAL,    "stretch.radial1",                   OUTPUT,      CONTINUOUS, CALCULATED, "m",     0.0,       0.0,     0.0,    o.stretchRadial1,       "Stretch of radial 1: length minus rest length (event indicator)")
VAR(331, REAL,    "stretch.radial2",                   OUTPUT,      CONTINUOUS, CALCULATED, "m",     0.0,       0.0,     0.0,    o.stretchRadial2,       "Stretch of radial 2: length minus rest length (event indicator)")
VAR(332, REAL,    "stretch.tension",                   OUTPUT,      CONTINUOUS, CALCULATED, "m",     0.0,       0.0,     0.0,    o.stretchTension,       "Stretch of the tension line: length minus rest length (event indicator)")
VAR(340, BOOLEAN, "taut.radial1",                      OUTPUT,      DISCRETE,   CALCULATED, "",      0,         0,       1,      o.tautRadial1,          "Radial 1 is taut (pulls)")
VAR(341, BOOLEAN, "taut.radial2",                      OUTPUT,      DISCRETE,   CALCULATED, "",      0,         0,       1,      o.tautRadial2,          "Radial 2 is taut (pulls)")
VAR(342, BOOLEAN, "taut.tension",                      OUTPUT,      DISCRETE,   CALCULATED, "",      0,         0,       1,      o.tautTension,          "The tension line is taut (pulls)")
VAR(350, REAL,    "energy.kinetic",                    OUTPUT,      CONTINUOUS, CALCULATED, "J",     0.0,       0.0,     0.0,    o.energyKinetic,        "Kinetic energy of the spider")
VAR(351, REAL,    "energy.elastic",                    OUTPUT,      CONTINUOUS, CALCULATED, "J",     0.0,       0.0,     0.0,    o.energyElastic,        "Elastic energy stored in the taut lines")
VAR(352, REAL,    "power.dissipation",                 OUTPUT,      CONTINUOUS, CALCULATED, "W",     0.0,       0.0,     0.0,    o.powerDissipation,     "Power taken out by drag (negative where the reference x-drag is anti-damping)")

/* state derivatives (model exchange), in state order */
VAR(400, REAL,    "der(position.x)",                   LOCAL,       CONTINUOUS, CALCULATED, "m/s",   0.0,       0.0,     0.0,    o.vx,                   "Derivative of position.x")
VAR(401, REAL,    "der(velocity.x)",                   LOCAL,       CONTINUOUS, CALCULATED, "m/s2",  0.0,       0.0,     0.0,    o.ax,                   "Derivative of velocity.x")
VAR(402, REAL,    "der(position.y)",                   LOCAL,       CONTINUOUS, CALCULATED, "m/s",   0.0,       0.0,     0.0,    o.vy,                   "Derivative of position.y")
VAR(403, REAL,    "der(velocity.y)",                   LOCAL,       CONTINUOUS, CALCULATED, "m/s2",  0.0,       0.0,     0.0,    o.ay,                   "Derivative of velocity.y")
VAR(404, REAL,    "der(energy.dissipated)",            LOCAL,       CONTINUOUS, CALCULATED, "W",     0.0,       0.0,     0.0,    o.powerDissipation,     "Derivative of energy.dissipated")
