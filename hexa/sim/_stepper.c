/* hexa.sim._stepper: the twin's physics steps without Python in between.
 *
 * One physics step of hexa.sim.world.World.step is: joint angles -> ticks, the AX-12A
 * compliance law of hexa.servo.ax12.AX12Bank.control, drive torques into ctrl, mj_step, and an
 * IMU sample into the ring when the step starts on an IMU instant. In Python that is about
 * twenty numpy calls on 18-element arrays per step; here it is one loop. The arithmetic is the
 * numpy path's, operation for operation and in the same order (compiled without contraction or
 * fast-math), so a run records the same data to the bit; tests/test_sim_stepper.py checks it.
 *
 * The stepper holds buffers of the numpy arrays it works on (they must not be replaced while
 * it lives) and calls MuJoCo's mj_step through the address the Python side found in the
 * mujoco package's own libmujoco, so nothing here depends on MuJoCo's headers.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef void (*mj_step_fn)(const void *model, void *data);

enum {
    Q, SCALE, ZERO, POS, GAIN, CTRL,
    GOAL, SETPOINT, STEP_LO, STEP_HI, IDLE, MARGIN_CW, MARGIN_CCW, GAIN_CW, GAIN_CCW,
    PUNCH, LIMIT, WHEEL, WHEEL_DUTY, DRIVEN, DUTY,
    IMU_SOURCE, IMU_ROWS, IMU_STATE,
    N_BUFFERS
};

static const char *const buffer_names[N_BUFFERS] = {
    "q", "scale", "zero", "pos", "gain", "ctrl",
    "goal", "setpoint", "step_lo", "step_hi", "idle", "margin_cw", "margin_ccw", "gain_cw",
    "gain_ccw", "punch", "limit", "wheel", "wheel_duty", "driven", "duty",
    "imu_source", "imu_rows", "imu_state",
};

typedef struct {
    PyObject_HEAD
    mj_step_fn mj_step;
    const void *model;
    void *data;
    Py_ssize_t n;
    Py_ssize_t imu_width;
    Py_ssize_t imu_capacity;
    long long decimation;
    long long heat_every;
    double dt;
    int held;
    Py_buffer buffers[N_BUFFERS];
} Stepper;

/* numpy's maximum/minimum: the first operand unless the comparison says otherwise, NaN wins */
static inline double np_max(double a, double b) { return (a >= b || a != a) ? a : b; }
static inline double np_min(double a, double b) { return (a <= b || a != a) ? a : b; }

static void release(Stepper *self) {
    for (int i = 0; i < self->held; i++) PyBuffer_Release(&self->buffers[i]);
    self->held = 0;
}

static void Stepper_dealloc(Stepper *self) {
    release(self);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int take(Stepper *self, int which, PyObject *obj, const char *format, Py_ssize_t items) {
    Py_buffer *view = &self->buffers[which];
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE;
    if (PyObject_GetBuffer(obj, view, flags) < 0) return -1;
    self->held = which + 1;
    int same = strcmp(view->format, format) == 0;
    if (strcmp(format, "q") == 0)  /* int64: 'l' on LP64 systems, 'q' elsewhere */
        same = view->itemsize == 8 && (!strcmp(view->format, "q") || !strcmp(view->format, "l"));
    if (!same || view->len != items * view->itemsize) {
        PyErr_Format(PyExc_ValueError, "stepper: %s must hold %zd items of format '%s'",
                     buffer_names[which], items, format);
        return -1;
    }
    return 0;
}

static int Stepper_init(Stepper *self, PyObject *args, PyObject *kwargs) {
    static char *keywords[] = {"mj_step", "model", "data", "dt", "decimation", "heat_every",
                               "arrays", NULL};
    unsigned long long step_address, model_address, data_address;
    PyObject *arrays;
    release(self);
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "KKKdLLO!", keywords, &step_address,
                                     &model_address, &data_address, &self->dt,
                                     &self->decimation, &self->heat_every, &PyTuple_Type,
                                     &arrays))
        return -1;
    if (!step_address || !model_address || !data_address) {
        PyErr_SetString(PyExc_ValueError, "stepper: null mj_step, model or data address");
        return -1;
    }
    if (self->decimation < 1 || self->heat_every < 1) {
        PyErr_SetString(PyExc_ValueError, "stepper: decimation and heat_every must be >= 1");
        return -1;
    }
    if (PyTuple_GET_SIZE(arrays) != N_BUFFERS) {
        PyErr_Format(PyExc_ValueError, "stepper: %d arrays expected", N_BUFFERS);
        return -1;
    }
    self->mj_step = (mj_step_fn)(uintptr_t)step_address;
    self->model = (const void *)(uintptr_t)model_address;
    self->data = (void *)(uintptr_t)data_address;
    Py_buffer probe;
    if (PyObject_GetBuffer(PyTuple_GET_ITEM(arrays, Q), &probe, PyBUF_ND) < 0) return -1;
    self->n = probe.len / (Py_ssize_t)sizeof(double);
    PyBuffer_Release(&probe);
    if (PyObject_GetBuffer(PyTuple_GET_ITEM(arrays, IMU_ROWS), &probe, PyBUF_ND) < 0) return -1;
    if (probe.ndim != 2) {
        PyBuffer_Release(&probe);
        PyErr_SetString(PyExc_ValueError, "stepper: imu_rows must be 2-D");
        return -1;
    }
    self->imu_capacity = probe.shape[0];
    self->imu_width = probe.shape[1];
    PyBuffer_Release(&probe);
    for (int i = 0; i < N_BUFFERS; i++) {
        const char *format = (i == IDLE || i == WHEEL) ? "?" : (i == IMU_STATE ? "q" : "d");
        Py_ssize_t items = self->n;
        if (i == IMU_SOURCE) items = self->imu_width - 1;
        if (i == IMU_ROWS) items = self->imu_capacity * self->imu_width;
        if (i == IMU_STATE) items = 3;
        if (i == CTRL) items = self->n;
        if (take(self, i, PyTuple_GET_ITEM(arrays, i), format, items) < 0) {
            release(self);
            return -1;
        }
    }
    return 0;
}

#define D(which) ((double *)self->buffers[which].buf)
#define B(which) ((const char *)self->buffers[which].buf)

/* run(n, k, profiled, any_wheel) -> steps taken: steps k, k+1, ... up to n of them, stopping
 * after one that ends on a multiple of heat_every (the caller heats the windings then). */
static PyObject *Stepper_run(Stepper *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "run(n, k, profiled, any_wheel)");
        return NULL;
    }
    long long count = PyLong_AsLongLong(args[0]);
    long long k = PyLong_AsLongLong(args[1]);
    int profiled = PyObject_IsTrue(args[2]);
    int any_wheel = PyObject_IsTrue(args[3]);
    if ((count == -1 || k == -1) && PyErr_Occurred()) return NULL;
    if (profiled < 0 || any_wheel < 0) return NULL;
    if (!self->held) {
        PyErr_SetString(PyExc_RuntimeError, "stepper not initialised");
        return NULL;
    }
    const Py_ssize_t n = self->n;
    const double *q = D(Q), *scale = D(SCALE), *zero = D(ZERO), *gain = D(GAIN);
    double *pos = D(POS), *ctrl = D(CTRL), *setpoint = D(SETPOINT), *duty_out = D(DUTY);
    const double *goal = D(GOAL), *step_lo = D(STEP_LO), *step_hi = D(STEP_HI);
    const double *margin_cw = D(MARGIN_CW), *margin_ccw = D(MARGIN_CCW);
    const double *gain_cw = D(GAIN_CW), *gain_ccw = D(GAIN_CCW);
    const double *punch = D(PUNCH), *limit = D(LIMIT), *wheel_duty = D(WHEEL_DUTY);
    const double *driven = D(DRIVEN), *imu_source = D(IMU_SOURCE);
    const char *idle = B(IDLE), *wheel = B(WHEEL);
    double *imu_rows = D(IMU_ROWS);
    long long *imu_state = (long long *)self->buffers[IMU_STATE].buf;
    const Py_ssize_t width = self->imu_width, capacity = self->imu_capacity;
    long long taken = 0;
    while (taken < count) {
        for (Py_ssize_t i = 0; i < n; i++) {
            double p = q[i] * scale[i];
            p = p + zero[i];
            pos[i] = p;
            double e;
            if (profiled) {
                double sp = idle[i] ? p : setpoint[i];
                e = goal[i] - sp;
                e = np_max(e, step_lo[i]);
                e = np_min(e, step_hi[i]);
                sp = sp + e;
                setpoint[i] = sp;
                e = sp - p;
            } else {
                e = goal[i] - p;
            }
            double a = fabs(e);
            int cw = e > 0.0;
            a = a - (cw ? margin_cw[i] : margin_ccw[i]);
            double duty = a * (cw ? gain_cw[i] : gain_ccw[i]);
            duty = duty + punch[i];
            duty = np_min(duty, limit[i]);
            duty = duty * (a > 0.0 ? 1.0 : 0.0);
            duty = copysign(duty, e);
            if (any_wheel && wheel[i]) duty = wheel_duty[i];
            duty = duty * driven[i];
            duty_out[i] = duty;
            ctrl[i] = duty * gain[i];
        }
        self->mj_step(self->model, self->data);
        long long step = k + taken;
        taken++;
        if (step % self->decimation == 0) {
            long long start = imu_state[0], filled = imu_state[1];
            Py_ssize_t index = (Py_ssize_t)((start + filled) % capacity);
            if (filled == capacity) {
                imu_state[0] = (start + 1) % capacity;
                imu_state[2] += 1;
            } else {
                imu_state[1] = filled + 1;
            }
            double *row = imu_rows + index * width;
            row[0] = (double)step * self->dt;
            memcpy(row + 1, imu_source, (size_t)(width - 1) * sizeof(double));
        }
        if ((k + taken) % self->heat_every == 0) break;
    }
    return PyLong_FromLongLong(taken);
}

static PyMethodDef Stepper_methods[] = {
    {"run", (PyCFunction)(void (*)(void))Stepper_run, METH_FASTCALL,
     "run(n, k, profiled, any_wheel) -> steps taken (stops after a heat_every multiple)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject StepperType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "hexa.sim._stepper.Stepper",
    .tp_doc = "The twin's physics steps (servo law, mj_step, IMU ring) in one loop.",
    .tp_basicsize = sizeof(Stepper),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Stepper_init,
    .tp_dealloc = (destructor)Stepper_dealloc,
    .tp_methods = Stepper_methods,
};

static struct PyModuleDef stepper_module = {
    PyModuleDef_HEAD_INIT, "_stepper", "The twin's compiled physics loop.", -1, NULL,
};

PyMODINIT_FUNC PyInit__stepper(void) {
    if (PyType_Ready(&StepperType) < 0) return NULL;
    PyObject *module = PyModule_Create(&stepper_module);
    if (module == NULL) return NULL;
    Py_INCREF(&StepperType);
    if (PyModule_AddObject(module, "Stepper", (PyObject *)&StepperType) < 0) {
        Py_DECREF(&StepperType);
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
