/* The table of the glue's test model (tests/test_fmu_glue.py): a step counter with a variable of
 * each type, in an order and with value references unlike the web's. Same columns as
 * fmu_src/variables.h. */

VAR(9,   REAL,    "elapsed",   OUTPUT,      CONTINUOUS, CALCULATED, "s",  0.0, 0.0,   0.0,  elapsed,   "Time since the start")
VAR(7,   INTEGER, "increment", PARAMETER,   FIXED,      EXACT,      "",   1,   -1000, 1000, increment, "Added to count at every doStep")
VAR(3,   INTEGER, "count",     OUTPUT,      DISCRETE,   CALCULATED, "",   0,   0,     0,    count,     "increment times the steps taken")
VAR(5,   BOOLEAN, "odd",       OUTPUT,      DISCRETE,   CALCULATED, "",   0,   0,     1,    odd,       "count is odd")
VAR(0,   REAL,    "time",      INDEPENDENT, CONTINUOUS, NONE,       "s",  0.0, 0.0,   0.0,  time,      "Simulation time")
