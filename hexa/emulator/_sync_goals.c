/* hexa.emulator._sync_goals: a SYNC WRITE of Goal Positions taken in one pass, in C.
 *
 * What hexa.emulator.dynamics.take_goals_python does for a bank of AX-12As whose register
 * file holds the servos' memories as native 16-bit words: check every slice of the SYNC
 * WRITE (a servo the chain has, a goal within 0..max and its angle limits, its Moving Speed
 * as the bank loaded it, not in wheel mode), and only if all pass, store each goal word and
 * load each changed goal into the bank (its goal word noted, the goal clamped to the angle
 * limits as AX12Bank.load_goals clamps it). The same checks, stores and floats as the
 * Python, in the same order; tests/test_sync_goals.py compares the two.
 *
 * take(words, params, row_of_id, half, speed_words, goal_words, wheel, any_wheel, limits,
 *      goal, layout) -> 0 (refused, nothing changed), 1 (taken), 2 (nothing to take)
 *
 * words: the file's memoryview of 'H'; params: address, 2, then (id, goal word) triples;
 * row_of_id: list of 256 ints (-1: no such servo); half: words per servo; speed_words,
 * goal_words: the bank's lists of ints; wheel: bool array; limits: list of (cw, ccw) float
 * pairs; goal: float64 array; layout: (cw word, ccw word, goal word, speed word, max goal).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

#define MAX_SLICES 256

static int word_at(const Py_buffer *b, Py_ssize_t i, long *out) {
    if (i < 0 || i >= b->len / 2) {
        PyErr_SetString(PyExc_IndexError, "sync goals: register word out of range");
        return -1;
    }
    *out = ((const unsigned short *)b->buf)[i];
    return 0;
}

static int long_item(PyObject *list, Py_ssize_t i, long *out) {
    if (i < 0 || i >= PyList_GET_SIZE(list)) {
        PyErr_SetString(PyExc_IndexError, "sync goals: row out of range");
        return -1;
    }
    *out = PyLong_AsLong(PyList_GET_ITEM(list, i));
    return (*out == -1 && PyErr_Occurred()) ? -1 : 0;
}

static PyObject *take(PyObject *module, PyObject *args) {
    (void)module;
    PyObject *words_obj, *row_of_id, *speed_words, *goal_words, *wheel_obj, *limits, *goal_obj;
    Py_buffer params;
    Py_ssize_t half;
    int any_wheel;
    long cw_word, ccw_word, goal_word, speed_word, max_goal;
    if (!PyArg_ParseTuple(args, "Oy*O!nO!O!OpO!O(lllll)", &words_obj, &params,
                          &PyList_Type, &row_of_id, &half, &PyList_Type, &speed_words,
                          &PyList_Type, &goal_words, &wheel_obj, &any_wheel,
                          &PyList_Type, &limits, &goal_obj,
                          &cw_word, &ccw_word, &goal_word, &speed_word, &max_goal))
        return NULL;
    Py_buffer words = {0}, wheel = {0}, goal = {0};
    PyObject *result = NULL;
    const unsigned char *p = params.buf;
    Py_ssize_t count = (params.len - 2) / 3;
    if (params.len < 2 || (params.len - 2) % 3 || count > MAX_SLICES) {
        PyErr_SetString(PyExc_ValueError, "sync goals: parameters are not (id, word) slices");
        goto done;
    }
    if (PyObject_GetBuffer(words_obj, &words, PyBUF_CONTIG | PyBUF_FORMAT) < 0) goto done;
    if (PyObject_GetBuffer(wheel_obj, &wheel, PyBUF_SIMPLE) < 0) goto done;
    if (PyObject_GetBuffer(goal_obj, &goal, PyBUF_CONTIG | PyBUF_FORMAT) < 0) goto done;
    if (words.itemsize != 2 || goal.itemsize != 8 || goal.format == NULL ||
        goal.format[strlen(goal.format) - 1] != 'd') {
        PyErr_SetString(PyExc_ValueError, "sync goals: words of 2 bytes, goals of float64");
        goto done;
    }
    /* the ids must be distinct (else the general path decides) */
    unsigned char seen[256] = {0};
    for (Py_ssize_t k = 0; k < count; k++) {
        unsigned char id = p[2 + 3 * k];
        if (seen[id]) { result = PyLong_FromLong(0); goto done; }
        seen[id] = 1;
    }
    Py_ssize_t rows[MAX_SLICES], bases[MAX_SLICES];
    long goals[MAX_SLICES];
    Py_ssize_t taken = 0;
    for (Py_ssize_t k = 0; k < count; k++) {
        const unsigned char *s = p + 2 + 3 * k;
        long row, value, speed;
        long g = s[1] | (long)s[2] << 8;
        if (long_item(row_of_id, s[0], &row) < 0) goto done;
        if (row < 0) continue;
        Py_ssize_t base = (Py_ssize_t)row * half;
        long cw, ccw;
        if (g > max_goal) { result = PyLong_FromLong(0); goto done; }
        if (word_at(&words, base + cw_word, &cw) < 0) goto done;
        if (cw > g) { result = PyLong_FromLong(0); goto done; }
        if (word_at(&words, base + ccw_word, &ccw) < 0) goto done;
        if (g > ccw) { result = PyLong_FromLong(0); goto done; }
        if (long_item(speed_words, row, &speed) < 0) goto done;
        if (word_at(&words, base + speed_word, &value) < 0) goto done;
        if (speed != value) { result = PyLong_FromLong(0); goto done; }
        if (any_wheel) {
            if (row >= wheel.len) {
                PyErr_SetString(PyExc_IndexError, "sync goals: wheel row out of range");
                goto done;
            }
            if (((const unsigned char *)wheel.buf)[row]) {
                result = PyLong_FromLong(0);
                goto done;
            }
        }
        rows[taken] = row;
        bases[taken] = base;
        goals[taken] = g;
        taken++;
    }
    if (!taken) { result = PyLong_FromLong(2); goto done; }
    for (Py_ssize_t k = 0; k < taken; k++) {   /* checked: nothing below refuses */
        Py_ssize_t row = rows[k];
        long g = goals[k], known;
        if (bases[k] + goal_word >= words.len / 2 || row >= goal.len / 8 ||
            row >= PyList_GET_SIZE(limits)) {
            PyErr_SetString(PyExc_IndexError, "sync goals: row out of range");
            goto done;
        }
        ((unsigned short *)words.buf)[bases[k] + goal_word] = (unsigned short)g;
        if (long_item(goal_words, row, &known) < 0) goto done;
        if (known == g) continue;
        PyObject *word = PyLong_FromLong(g);
        if (word == NULL || PyList_SetItem(goal_words, row, word) < 0) goto done;
        PyObject *pair = PyList_GET_ITEM(limits, row);
        if (!PyTuple_Check(pair) || PyTuple_GET_SIZE(pair) != 2) {
            PyErr_SetString(PyExc_TypeError, "sync goals: limits are (cw, ccw) pairs");
            goto done;
        }
        double low = PyFloat_AsDouble(PyTuple_GET_ITEM(pair, 0));
        double high = PyFloat_AsDouble(PyTuple_GET_ITEM(pair, 1));
        if (PyErr_Occurred()) goto done;
        double v = low > (double)g ? low : (double)g;  /* low if low > goal else goal */
        ((double *)goal.buf)[row] = high < v ? high : v;  /* high if high < value else value */
    }
    result = PyLong_FromLong(1);
done:
    PyBuffer_Release(&params);
    if (words.obj) PyBuffer_Release(&words);
    if (wheel.obj) PyBuffer_Release(&wheel);
    if (goal.obj) PyBuffer_Release(&goal);
    return result;
}

static PyMethodDef methods[] = {
    {"take", take, METH_VARARGS,
     "Check and take a SYNC WRITE of Goal Positions: 0 refused, 1 taken, 2 nothing to take."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "hexa.emulator._sync_goals",
    "A SYNC WRITE of Goal Positions taken in one pass (hexa.emulator.dynamics).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__sync_goals(void) { return PyModule_Create(&module_def); }
