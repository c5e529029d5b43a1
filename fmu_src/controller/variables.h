/* The one table of the controller FMU's variables (same columns as ../variables.h).
 *
 * build_fmu.py reads this file to write the controller's modelDescription.xml; the shared glue
 * expands it into the get/set code and the range checks. Descriptions: no commas or quotes.
 */

VAR(0,   REAL,    "time",                    INDEPENDENT, CONTINUOUS, NONE,       "s",    0.0,     0.0,     0.0,    time,             "Simulation time")

/* the law (pid.h) */
VAR(1,   REAL,    "controller.kp",           PARAMETER,   FIXED,      EXACT,      "1",    0.0,     -1e3,    1e3,    p.kp,             "Proportional gain kp: metres of line per metre of position error")
VAR(2,   REAL,    "controller.ti",           PARAMETER,   FIXED,      EXACT,      "s",    0.0,     0.0,     1e3,    p.ti,             "Integral time ti (0 switches integral action off)")
VAR(3,   REAL,    "controller.td",           PARAMETER,   FIXED,      EXACT,      "s",    0.0,     0.0,     1e3,    p.td,             "Derivative time td; the derivative acts on the measured velocity")
VAR(4,   REAL,    "controller.tf",           PARAMETER,   FIXED,      EXACT,      "s",    0.0,     0.0,     10.0,   p.tf,             "Time constant tf of the first-order derivative filter (0: unfiltered)")
VAR(5,   REAL,    "controller.samplePeriod", PARAMETER,   FIXED,      EXACT,      "s",    5e-4,    1e-7,    10.0,   p.samplePeriod,   "Sample period Ts; the master may step at any size (each sample takes the inputs of the step it falls in)")
VAR(6,   REAL,    "controller.setpoint",     PARAMETER,   FIXED,      EXACT,      "m",    0.0,     -1.0,    1.0,    p.setpoint,       "Position the controller holds the spider at (0: the web's rest point)")
VAR(7,   REAL,    "controller.outputMin",    PARAMETER,   FIXED,      EXACT,      "m",    -2e-3,   -1.0,    0.0,    p.outputMin,      "Travel limit: most line the spider can reel in (negative)")
VAR(8,   REAL,    "controller.outputMax",    PARAMETER,   FIXED,      EXACT,      "m",    2e-3,    0.0,     1.0,    p.outputMax,      "Travel limit: most line the spider can pay out")
VAR(9,   REAL,    "controller.rateLimit",    PARAMETER,   FIXED,      EXACT,      "m/s",  0.3,     1e-9,    1e3,    p.rateLimit,      "Rate limit: fastest the spider can reel in or pay out")
VAR(10,  REAL,    "controller.enableTime",   PARAMETER,   FIXED,      EXACT,      "s",    0.0,     -1e9,    1e9,    p.enableTime,     "The controller acts on samples from this time on (the release); before it the output is 0")

/* inputs */
VAR(100, REAL,    "measurement.position",    INPUT,       CONTINUOUS, NONE,       "m",    0.0,     -1.0,    1.0,    u.position,       "Measured position (the web's position.y)")
VAR(101, REAL,    "measurement.velocity",    INPUT,       CONTINUOUS, NONE,       "m/s",  0.0,     -1e3,    1e3,    u.velocity,       "Measured velocity (the web's velocity.y)")

/* outputs */
VAR(200, REAL,    "output",                  OUTPUT,      DISCRETE,   CALCULATED, "m",    0.0,     0.0,     0.0,    x.output,         "Line paid out (positive) or reeled in (negative): the web's input.tensionRestLengthChange")
VAR(201, BOOLEAN, "saturated",               OUTPUT,      DISCRETE,   CALCULATED, "",     0,       0,       1,      x.saturated,      "The last sample hit a travel or rate limit")
VAR(202, REAL,    "integral",                OUTPUT,      DISCRETE,   CALCULATED, "m",    0.0,     0.0,     0.0,    x.integral,       "Integral term of the last sample")
VAR(203, REAL,    "derivative",              OUTPUT,      DISCRETE,   CALCULATED, "m",    0.0,     0.0,     0.0,    x.derivative,     "Filtered derivative term of the last sample")
