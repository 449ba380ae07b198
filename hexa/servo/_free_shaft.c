/* hexa.servo._free_shaft: a free AX-12A shaft's steps without Python in between.
 *
 * One step of hexa.servo.free_shaft.FreeShaft (its _Shaft._integrate) is the AX-12A law of
 * hexa.servo.ax12.AX12Bank.control_one for a bank of one servo, then the shaft's implicit
 * back-EMF damping and its Coulomb friction. In Python that is some forty float operations
 * and a dozen attribute look-ups a step; here it is one loop. The arithmetic is the Python
 * path's, operation for operation and in the same order (compiled without contraction or
 * fast-math; builtins min/max as CPython compares), so a contact detector predicts the same
 * positions to the bit; tests/test_free_shaft_compiled.py checks it.
 *
 * The integrator holds buffers of the bank's one-element numpy arrays (they must not be
 * replaced while it lives: AX12Bank updates them in place).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

enum {
    GOAL, SETPOINT, STEP_LO, STEP_HI, IDLE, MARGIN_CW, MARGIN_CCW, GAIN_CW, GAIN_CCW,
    PUNCH, LIMIT, WHEEL, WHEEL_DUTY, DRIVEN, DUTY, ENABLED,
    N_BUFFERS
};

static const char *const buffer_names[N_BUFFERS] = {
    "goal", "setpoint", "step_lo", "step_hi", "idle", "margin_cw", "margin_ccw", "gain_cw",
    "gain_ccw", "punch", "limit", "wheel", "wheel_duty", "driven", "duty", "enabled",
};

typedef struct {
    PyObject_HEAD
    int held;
    Py_buffer buffers[N_BUFFERS];
} Integrator;

/* CPython's max(a, b) / min(a, b) of two floats: the first unless the second compares
 * greater (smaller), so a NaN first operand stays */
static inline double py_max(double a, double b) { return b > a ? b : a; }
static inline double py_min(double a, double b) { return b < a ? b : a; }
/* free_shaft._sign: -1, 0 or 1 (0 for either zero and for NaN) */
static inline double sign_of(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

static void release(Integrator *self) {
    for (int i = 0; i < self->held; i++) PyBuffer_Release(&self->buffers[i]);
    self->held = 0;
}

static void Integrator_dealloc(Integrator *self) {
    release(self);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int Integrator_init(Integrator *self, PyObject *args, PyObject *kwargs) {
    static char *keywords[] = {"arrays", NULL};
    PyObject *arrays;
    release(self);
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O!", keywords, &PyTuple_Type, &arrays))
        return -1;
    if (PyTuple_GET_SIZE(arrays) != N_BUFFERS) {
        PyErr_Format(PyExc_ValueError, "free shaft: %d arrays expected", N_BUFFERS);
        return -1;
    }
    for (int i = 0; i < N_BUFFERS; i++) {
        Py_buffer *view = &self->buffers[i];
        int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE;
        if (PyObject_GetBuffer(PyTuple_GET_ITEM(arrays, i), view, flags) < 0) {
            release(self);
            return -1;
        }
        self->held = i + 1;
        const char *format = (i == IDLE || i == WHEEL || i == ENABLED) ? "?" : "d";
        if (strcmp(view->format, format) != 0 || view->len != view->itemsize) {
            PyErr_Format(PyExc_ValueError, "free shaft: %s must hold 1 item of format '%s'",
                         buffer_names[i], format);
            release(self);
            return -1;
        }
    }
    return 0;
}

#define D(which) ((double *)self->buffers[which].buf)
#define B(which) (*(const char *)self->buffers[which].buf)

/* run(steps, w, pos, time, dt, inertia, coulomb, drive, damping, scale, high, profiled,
 *     symmetric, any_wheel) -> (w, pos, time): _Shaft._integrate's loop over FreeShaft's law */
static PyObject *Integrator_run(Integrator *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 14) {
        PyErr_SetString(PyExc_TypeError,
                        "run(steps, w, pos, time, dt, inertia, coulomb, drive, damping, scale, "
                        "high, profiled, symmetric, any_wheel)");
        return NULL;
    }
    if (!self->held) {
        PyErr_SetString(PyExc_RuntimeError, "free shaft integrator not initialised");
        return NULL;
    }
    long long steps = PyLong_AsLongLong(args[0]);
    if (steps == -1 && PyErr_Occurred()) return NULL;
    double f[10];
    for (int i = 0; i < 10; i++) {
        f[i] = PyFloat_AsDouble(args[1 + i]);
        if (f[i] == -1.0 && PyErr_Occurred()) return NULL;
    }
    int profiled = PyObject_IsTrue(args[11]);
    int symmetric = PyObject_IsTrue(args[12]);
    int any_wheel = PyObject_IsTrue(args[13]);
    if (profiled < 0 || symmetric < 0 || any_wheel < 0) return NULL;
    double w = f[0], pos = f[1], time = f[2];
    const double dt = f[3], inertia = f[4], coulomb = f[5], drive = f[6], damping = f[7];
    const double scale = f[8], high = f[9];
    double *setpoint = D(SETPOINT), *duty_out = D(DUTY);
    const double goal = *D(GOAL), step_lo = *D(STEP_LO), step_hi = *D(STEP_HI);
    const double margin_cw = *D(MARGIN_CW), margin_ccw = *D(MARGIN_CCW);
    const double gain_cw = *D(GAIN_CW), gain_ccw = *D(GAIN_CCW);
    const double punch = *D(PUNCH), limit = *D(LIMIT), wheel_duty = *D(WHEEL_DUTY);
    const double driven = *D(DRIVEN);
    const int idle = B(IDLE), wheel = B(WHEEL), enabled = B(ENABLED);
    for (long long k = 0; k < steps; k++) {
        /* AX12Bank.control_one(pos) */
        double e;
        if (profiled) {
            double sp = idle ? pos : *setpoint;
            e = goal - sp;
            e = py_min(py_max(e, step_lo), step_hi);
            sp += e;
            *setpoint = sp;
            e = sp - pos;
        } else {
            e = goal - pos;
        }
        double a = fabs(e), duty;
        if (symmetric || !(e > 0.0)) {
            a -= margin_ccw;
            duty = a * gain_ccw;
        } else {
            a -= margin_cw;
            duty = a * gain_cw;
        }
        duty += punch;
        duty = py_min(duty, limit);
        duty *= a > 0.0 ? 1.0 : 0.0;
        duty = copysign(duty, e);
        if (any_wheel && wheel) duty = wheel_duty;
        duty *= driven;
        *duty_out = duty;
        /* at rest and undriven (AX12Bank.settled): it stays put */
        if (duty == 0.0 && w == 0.0 && !(*setpoint != goal && enabled && !wheel)) {
            time += (double)(steps - k) * dt;
            return Py_BuildValue("(ddd)", w, pos, time);
        }
        double tau = drive * duty;
        double momentum = inertia * w;
        double denominator = inertia + dt * damping;
        double free = (momentum + dt * tau) / denominator;
        double moved = (momentum + dt * (tau - coulomb * sign_of(free))) / denominator;
        if (sign_of(moved) != sign_of(free)) moved = 0.0;
        w = moved;
        pos += w * scale;
        pos = py_min(py_max(pos, 0.0), high);
        time += dt;
    }
    return Py_BuildValue("(ddd)", w, pos, time);
}

static PyMethodDef Integrator_methods[] = {
    {"run", (PyCFunction)(void (*)(void))Integrator_run, METH_FASTCALL,
     "run(steps, w, pos, time, dt, inertia, coulomb, drive, damping, scale, high, profiled, "
     "symmetric, any_wheel) -> (w, pos, time)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject IntegratorType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "hexa.servo._free_shaft.Integrator",
    .tp_doc = "A free AX-12A shaft's steps (the servo law, damping, friction) in one loop.",
    .tp_basicsize = sizeof(Integrator),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Integrator_init,
    .tp_dealloc = (destructor)Integrator_dealloc,
    .tp_methods = Integrator_methods,
};

static struct PyModuleDef free_shaft_module = {
    PyModuleDef_HEAD_INIT, "_free_shaft", "A free AX-12A shaft's compiled steps.", -1, NULL,
};

PyMODINIT_FUNC PyInit__free_shaft(void) {
    if (PyType_Ready(&IntegratorType) < 0) return NULL;
    PyObject *module = PyModule_Create(&free_shaft_module);
    if (module == NULL) return NULL;
    Py_INCREF(&IntegratorType);
    if (PyModule_AddObject(module, "Integrator", (PyObject *)&IntegratorType) < 0) {
        Py_DECREF(&IntegratorType);
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
