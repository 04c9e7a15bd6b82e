/* The per-point loop of servolab.sim.cosim._run, in C.
 *
 * Per sampling instant the Python loop spent ~10-15 us in the interpreter (a doStep, a
 * GetReal, the measurement dict, the command dict taken apart, a SetReal, the records),
 * more than a small FMU's step and often more than the controller.  This loop does the
 * same, in the same order, calling the FMU through the function pointers of the Plant's
 * library and Python only for the controller, the sensors and what is not the common case
 * (a System's Python methods, Integer/Boolean inputs, a command the fast path does not
 * take, errors), which it hands to the Python functions cosim.py passes in.  The timing
 * semantics are those in cosim.py's module docstring; the arrays are cosim.py's, passed
 * by address and kept alive by the caller for the call. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef int (*DoStepFn)(void *, double, double, int);
typedef int (*GetRealFn)(void *, const unsigned int *, size_t, double *);
typedef int (*SetRealFn)(void *, const unsigned int *, size_t, const double *);

#define FMI2_WARNING 1      /* a status above it is a failure (as fmpy tests it) */

/* How the loop reaches the plant: a Plant's FMI functions, or a System's Python methods. */
typedef struct {
    void *handle;
    DoStepFn do_step;
    GetRealFn get_real;
    SetRealFn set_real;
    const unsigned int *trace_vr, *input_vr;
    Py_ssize_t n_trace, n_real;
    PyObject *step, *read_row, *apply;      /* Python callables where the pointers are 0 */
    PyObject *apply_whole;                  /* Integer and Boolean inputs, or None */
    PyObject *fail;                         /* fail(function, status, t) raises */
    PyObject *plant;                        /* its time is set before fail is called */
} Ports;

static void *address(PyObject *tuple, Py_ssize_t i)
{
    return PyLong_AsVoidPtr(PyTuple_GET_ITEM(tuple, i));
}

/* A function's address (an integer from ctypes) as a function pointer: through uintptr_t,
 * as POSIX allows (dlsym's result is used the same way). */
static uintptr_t function_address(PyObject *tuple, Py_ssize_t i)
{
    return (uintptr_t)PyLong_AsVoidPtr(PyTuple_GET_ITEM(tuple, i));
}

/* ports: (handle, do_step, get_real, set_real, trace_vr, n_trace, input_vr, n_real) as
 * integers, or None; step, read_row, apply: the Python callables used for None. */
static int parse_ports(Ports *P, PyObject *ports)
{
    if (ports == Py_None) return 0;
    if (!PyTuple_Check(ports) || PyTuple_GET_SIZE(ports) != 8) {
        PyErr_SetString(PyExc_TypeError, "ports: a tuple of 8 integers or None");
        return -1;
    }
    P->handle = address(ports, 0);
    P->do_step = (DoStepFn)function_address(ports, 1);
    P->get_real = (GetRealFn)function_address(ports, 2);
    P->set_real = (SetRealFn)function_address(ports, 3);
    P->trace_vr = address(ports, 4);
    P->n_trace = PyLong_AsSsize_t(PyTuple_GET_ITEM(ports, 5));
    P->input_vr = address(ports, 6);
    P->n_real = PyLong_AsSsize_t(PyTuple_GET_ITEM(ports, 7));
    return PyErr_Occurred() ? -1 : 0;
}

/* plant.time = t (a Plant stepped by its function pointers keeps its time there). */
static int set_time(PyObject *plant, double t)
{
    PyObject *now = PyFloat_FromDouble(t);
    int rc = now ? PyObject_SetAttrString(plant, "time", now) : -1;
    Py_XDECREF(now);
    return rc;
}

/* The error of a failing FMI call, raised by the Python `fail`; `now` the plant's time
 * (the last point it reached), `t` the point the call was for. */
static int failed(const Ports *P, const char *function, int status, double now, double t)
{
    PyObject *r;
    if (set_time(P->plant, now)) return -1;
    r = PyObject_CallFunction(P->fail, "sid", function, status, t);
    Py_XDECREF(r);      /* fail raises; a return is an internal error */
    if (r) PyErr_Format(PyExc_RuntimeError, "%s failed with status %d", function, status);
    return -1;
}

static int call_py(PyObject *fn, PyObject *arg)
{
    PyObject *r = arg ? PyObject_CallOneArg(fn, arg) : PyObject_CallNoArgs(fn);
    Py_XDECREF(arg);
    if (!r) return -1;
    Py_DECREF(r);
    return 0;
}

static int step_to(const Ports *P, double t0, double t)
{
    if (!P->do_step) return call_py(P->step, PyFloat_FromDouble(t));
    {
        int status = P->do_step(P->handle, t0, t - t0, 1);
        return status > FMI2_WARNING ? failed(P, "fmi2DoStep", status, t0, t) : 0;
    }
}

static int read_row(const Ports *P, Py_ssize_t p, double *row, double t)
{
    if (!P->get_real) return call_py(P->read_row, PyLong_FromSsize_t(p));
    if (P->n_trace) {
        int status = P->get_real(P->handle, P->trace_vr, (size_t)P->n_trace, row);
        if (status > FMI2_WARNING) return failed(P, "fmi2GetReal", status, t, t);
    }
    return 0;
}

static int apply_inputs(const Ports *P, const double *values, double t)
{
    if (!P->set_real) return call_py(P->apply, NULL);
    if (P->n_real) {
        int status = P->set_real(P->handle, P->input_vr, (size_t)P->n_real, values);
        if (status > FMI2_WARNING) return failed(P, "fmi2SetReal", status, t, t);
    }
    return P->apply_whole == Py_None ? 0 : call_py(P->apply_whole, NULL);
}

/* {name: None} for the output names, in their order: the keys the measurements copy. */
static PyObject *measurement_keys(PyObject *names)
{
    Py_ssize_t i, n = PyTuple_GET_SIZE(names);
    PyObject *keys = PyDict_New();
    if (!keys) return NULL;
    for (i = 0; i < n; i++) {
        if (PyDict_SetItem(keys, PyTuple_GET_ITEM(names, i), Py_None) < 0) {
            Py_DECREF(keys);
            return NULL;
        }
    }
    return keys;
}

/* The measurements y: {output name: value} from the trace row (a fresh dict per sample,
 * as a controller may keep the one it was given), a copy of `keys` whose values are set:
 * a new dict grows several times while the names are inserted, the copy has its size. */
static PyObject *measurements(PyObject *keys, PyObject *names, const double *row)
{
    Py_ssize_t i, n = PyTuple_GET_SIZE(names);
    PyObject *y = PyDict_Copy(keys);
    if (!y) return NULL;
    for (i = 0; i < n; i++) {
        PyObject *v = PyFloat_FromDouble(row[i]);
        if (!v || PyDict_SetItem(y, PyTuple_GET_ITEM(names, i), v) < 0) {
            Py_XDECREF(v);
            Py_DECREF(y);
            return NULL;
        }
        Py_DECREF(v);
    }
    return y;
}

/* What the loop calls for controller(t, y): if the __call__ of the controller's class is a
 * Python function the controller gets as a method, that function (a new reference) with
 * *with_self set, called with the controller first (an instance call looks the method up and
 * packs the arguments into a tuple at every sample; a class whose __call__ changes during a
 * run keeps the one of its start); else a new reference to the controller. */
static PyObject *call_target(PyObject *controller, int *with_self)
{
    PyObject *function = PyObject_GetAttrString((PyObject *)Py_TYPE(controller), "__call__");
    PyObject *method = function ? PyObject_GetAttrString(controller, "__call__") : NULL;
    PyObject *target = controller;
    if (!method) PyErr_Clear();     /* a callable hiding __call__: called as it is */
    /* a method of the class's function: not a staticmethod, nor one set on the instance */
    *with_self = method && PyFunction_Check(function) && PyMethod_Check(method) &&
                 PyMethod_GET_SELF(method) == controller &&
                 PyMethod_GET_FUNCTION(method) == function;
    if (*with_self) target = function;
    Py_INCREF(target);
    Py_XDECREF(function);
    Py_XDECREF(method);
    return target;
}

/* The controller's command into values: 1 taken, 0 None, -1 error.  A dict of known Real
 * input names to finite floats or ints is taken here; anything else (Integer or Boolean
 * inputs, other numbers, unknown names, non-finite values, not a dict) by the Python
 * update, which converts, checks and raises as cosim._Commands.update documents. */
static int take_command(PyObject *command, PyObject *index, Py_ssize_t n_real, double *values,
                        PyObject *update, double t, PyObject *controller)
{
    Py_ssize_t pos = 0;
    PyObject *key, *val, *r;
    if (command == Py_None) return 0;
    if (PyDict_CheckExact(command)) {
        while (PyDict_Next(command, &pos, &key, &val)) {
            PyObject *slot = PyDict_GetItemWithError(index, key);
            Py_ssize_t i;
            double v;
            if (!slot) {
                if (PyErr_Occurred()) return -1;
                goto general;
            }
            i = PyLong_AsSsize_t(slot);
            if (i < 0 || i >= n_real) goto general;
            if (PyFloat_Check(val)) v = PyFloat_AS_DOUBLE(val);
            else if (PyLong_CheckExact(val)) {
                v = PyLong_AsDouble(val);
                if (v == -1.0 && PyErr_Occurred()) { PyErr_Clear(); goto general; }
            } else goto general;
            if (!isfinite(v)) goto general;
            values[i] = v;
        }
        return 1;
    }
general:
    r = PyObject_CallFunction(update, "dOO", t, command, controller);
    if (!r) return -1;
    pos = PyObject_IsTrue(r);
    Py_DECREF(r);
    return (int)pos;
}

static PyObject *run(PyObject *self, PyObject *args)
{
    Py_ssize_t times_a, flags_a, n_points, trace_a, trace_stride, cmd_a, cmd_stride, values_a;
    Py_ssize_t n_inputs, n_real_index, p, k = 0;
    PyObject *out_names, *ports, *controller, *update, *index, *sense, *controller_error, *plant;
    PyObject *keys, *target;
    int immediate, pending = 0, with_self;
    Ports P = {0};
    const double *times;
    const unsigned char *flags;
    double *values, t = 0.0, t_prev = 0.0;
    (void)self;

    if (!PyArg_ParseTuple(args, "nnnnnnnnnO!OOOOOOOOO!nOOpO", &times_a, &flags_a, &n_points,
                          &trace_a, &trace_stride, &cmd_a, &cmd_stride, &values_a, &n_inputs,
                          &PyTuple_Type, &out_names, &ports, &P.step, &P.read_row, &P.apply,
                          &P.apply_whole, &P.fail, &controller, &update, &PyDict_Type, &index,
                          &n_real_index, &sense, &controller_error, &immediate, &plant))
        return NULL;
    P.plant = plant;
    if (parse_ports(&P, ports)) return NULL;
    target = call_target(controller, &with_self);
    keys = measurement_keys(out_names);
    if (!keys) { Py_DECREF(target); return NULL; }
    times = (const double *)times_a;
    flags = (const unsigned char *)flags_a;
    values = (double *)values_a;
    if (n_points > 0) t = t_prev = times[0];

    for (p = 0; p < n_points; p++) {
        double *row = (double *)((char *)trace_a + p * trace_stride) + 1;
        int sample = flags[p] & 1, apply = flags[p] & 2, taken;
        PyObject *y, *tt, *command, *args[3];
        t = times[p];
        if (p) {
            if (step_to(&P, t_prev, t)) goto fail;
            t_prev = t;
            if (read_row(&P, p, row, t)) goto fail;
        }
        if (apply && pending && !sample) {
            if (apply_inputs(&P, values, t)) goto fail;
            pending = 0;
        }
        if (!sample) continue;
        if (PyErr_CheckSignals() < 0) goto fail;   /* Ctrl-C between controller calls */
        y = measurements(keys, out_names, row);
        if (!y) goto fail;
        if (sense != Py_None) {
            PyObject *r = PyObject_CallFunction(sense, "nndO", k, p, t, y);
            if (!r) { Py_DECREF(y); goto fail; }
            Py_DECREF(r);
        }
        if (pending) {      /* delay == Ts: the previous command takes effect now */
            if (apply_inputs(&P, values, t)) { Py_DECREF(y); goto fail; }
            pending = 0;
        }
        tt = PyFloat_FromDouble(t);
        if (!tt) { Py_DECREF(y); goto fail; }
        args[0] = controller, args[1] = tt, args[2] = y;
        command = with_self ? PyObject_Vectorcall(target, args, 3, NULL) :
            PyObject_Vectorcall(target, args + 1, 2 | PY_VECTORCALL_ARGUMENTS_OFFSET, NULL);
        Py_DECREF(y);
        if (!command && !PyErr_ExceptionMatches(PyExc_Exception)) {
            Py_DECREF(tt);  /* KeyboardInterrupt, SystemExit: as they are */
            goto fail;
        }
        if (!command) {     /* the ControllerError, raised from the controller's exception */
            PyObject *type, *value, *tb, *r;
            PyErr_Fetch(&type, &value, &tb);
            PyErr_NormalizeException(&type, &value, &tb);
            if (tb) PyException_SetTraceback(value, tb);
            r = PyObject_CallFunctionObjArgs(controller_error, tt, value, NULL);
            Py_XDECREF(r);
            Py_XDECREF(type); Py_XDECREF(value); Py_XDECREF(tb); Py_DECREF(tt);
            if (r) PyErr_SetString(PyExc_RuntimeError, "controller_error returned");
            goto fail;
        }
        Py_DECREF(tt);
        taken = take_command(command, index, n_real_index, values, update, t, controller);
        Py_DECREF(command);
        if (taken < 0) goto fail;
        if (taken) {
            if (immediate) {
                if (apply_inputs(&P, values, t)) goto fail;
            } else {
                pending = 1;
            }
        }
        memcpy((char *)cmd_a + k * cmd_stride, values, sizeof(double) * (size_t)n_inputs);
        k++;
    }
    Py_DECREF(keys);
    Py_DECREF(target);
    if (P.do_step && set_time(plant, t)) return NULL;
    return PyLong_FromSsize_t(k);

fail:
    Py_DECREF(keys);
    Py_DECREF(target);
    if (P.do_step) {    /* the Plant's time: the last point it reached */
        PyObject *type, *value, *tb;
        PyErr_Fetch(&type, &value, &tb);
        if (set_time(plant, t_prev)) PyErr_Clear();
        PyErr_Restore(type, value, tb);
    }
    return NULL;
}

static PyMethodDef methods[] = {
    {"run", run, METH_VARARGS, "The co-simulation loop of servolab.sim.cosim._run."},
    {NULL, NULL, 0, NULL}
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_loop", "The co-simulation loop in C (servolab.sim.cosim).", -1,
    methods, NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC PyInit__loop(void)
{
    return PyModule_Create(&module);
}
