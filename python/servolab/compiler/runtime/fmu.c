/* servolab runtime: the FMU as one translation unit.
 *
 * Compile this file alone: it includes the runtime (FMI layer, solvers, linear
 * algebra) and the generated model.c.  Every symbol but the fmi2* API is
 * static, so the sources of several FMUs link into one program, and FMUs built
 * from sources and loaded into one process (RTLD_GLOBAL included) cannot bind
 * to each other's functions or tables.  Define FMI2_FUNCTION_PREFIX (e.g.
 * -DFMI2_FUNCTION_PREFIX=PWMDrive_) to prefix the API names, as the FMI 2.0
 * headers specify.
 *
 * servolab's own build compiles this file twice, in parallel, and links the two
 * objects: with -DSL_UNIT=1 the solver (with the linear algebra, the tables
 * and the model functions it calls), with -DSL_UNIT=2 the rest (see model.h).
 *
 * GCC unrolls the solver's loops (their trip counts are the model's sizes,
 * constants here): a fifth fewer instructions in a switched drive's run, for
 * ~0.5 s more compile time; not the generated model code, where it would
 * double the compile time of the arm plants. */
#if !defined(SL_UNIT) || SL_UNIT == 2
#include "fmi2.c"
#elif defined(__GNUC__)
/* model.h declares static the functions only the other unit defines (and calls) */
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#if !defined(SL_UNIT) || SL_UNIT == 1
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC push_options
#pragma GCC optimize ("unroll-loops")
#endif
#include "solver.c"
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC pop_options
#endif
#endif
#include "linalg.c"
#if !defined(SL_UNIT) || SL_UNIT == 2
#include "nonlinear.c"
#else
#define SL_SOLVER_UNIT
#endif
#include "model.c"
