/* servolab runtime: the FMU as one translation unit.
 *
 * Compile this file alone: it includes the runtime (FMI layer, solvers, linear
 * algebra) and the generated model.c.  Every symbol but the fmi2* API is
 * static, so the sources of several FMUs link into one program, and FMUs built
 * from sources and loaded into one process (RTLD_GLOBAL included) cannot bind
 * to each other's functions or tables.  Define FMI2_FUNCTION_PREFIX (e.g.
 * -DFMI2_FUNCTION_PREFIX=PWMDrive_) to prefix the API names, as the FMI 2.0
 * headers specify. */
#include "fmi2.c"
#include "solver.c"
#include "linalg.c"
#include "nonlinear.c"
#include "model.c"
