/* The PyBullet plant's side of the runner's steps (vic/cosim/runner.py), in C through Python's
 * C API: a run of steps without the interpreter between PyBullet's calls and the controller's.
 *
 * PyBullet is a Python extension, so its functions are called here as Python called them:
 * the same functions, bound the same way (vic.plant.arm.ArmPlant.stepping_calls), on the
 * same numbers, in the same order; a run's rows are those of the loop written in Python, bit
 * for bit (tests/test_loop.py). A step:
 *   the controller's part (loop.c's loop_pybullet: the state into the row, the inputs, the
 *   torque clipped at the peak torques); the joint damping; setJointMotorControlArray; the
 *   plant's own Python if it has some (pushes before the step, the glass drawn after it);
 *   stepSimulation; getJointStates into the state; with Jacobi coupling loop_exchange; and
 *   where the arm may touch a solid obstacle (loop_near) the sum of the normal forces of
 *   getContactPoints into the row.
 * Python keeps what happens now and then: the head and the obstacles moving (the events of
 * the block's steps, which end a call) and a torque that is not finite (the plant refuses it).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "loop.h"

/* What one call works with: ArmPlant.stepping_calls's objects, the run's StopRequest, and
 * the names and the empty argument tuple it calls with. */
typedef struct {
    PyObject *set_torques, *torque_keywords, *step_simulation, *joint_states, *contacts,
        *before_step, *after_step, *stop;
    PyObject *no_arguments, *forces, *signum;
} Calls;

/* f(*arguments, **keywords), its result dropped: 0, or -1 with Python's exception set. */
static int call(PyObject *f, PyObject *arguments, PyObject *keywords) {
    PyObject *result = PyObject_Call(f, arguments, keywords);
    Py_XDECREF(result);
    return result == NULL ? -1 : 0;
}

/* The torque of the step (`applied`, less the joint damping's d * dq) to the motors. */
static int set_torques(const Loop *L, const Calls *c) {
    size_t n = L->n_joints;
    PyObject *forces = PyList_New((Py_ssize_t)n);
    if (forces == NULL) return -1;
    for (size_t j = 0; j < n; j++) {
        double tau = L->applied[j];
        if (L->damping != NULL) tau -= L->damping[j] * L->state[n + j];
        PyObject *value = PyFloat_FromDouble(tau);
        if (value == NULL) {
            Py_DECREF(forces);
            return -1;
        }
        PyList_SET_ITEM(forces, (Py_ssize_t)j, value);
    }
    int error = PyDict_SetItem(c->torque_keywords, c->forces, forces);
    Py_DECREF(forces);
    return error ? -1 : call(c->set_torques, c->no_arguments, c->torque_keywords);
}

/* Item i of tuple `t` as a float, or -1 with Python's exception set. */
static int item(PyObject *t, Py_ssize_t i, double *out, const char *what) {
    if (!PyTuple_Check(t) || PyTuple_GET_SIZE(t) <= i) {
        PyErr_Format(PyExc_TypeError, "PyBullet's %s: expected tuples of at least %zd items",
                     what, i + 1);
        return -1;
    }
    *out = PyFloat_AsDouble(PyTuple_GET_ITEM(t, i));
    return *out == -1.0 && PyErr_Occurred() ? -1 : 0;
}

/* getJointStates' positions then velocities into `state` (2N). */
static int read_state(Loop *L, const Calls *c) {
    PyObject *states = PyObject_Call(c->joint_states, c->no_arguments, NULL);
    if (states == NULL) return -1;
    size_t n = L->n_joints;
    int error = !PyTuple_Check(states) || PyTuple_GET_SIZE(states) != (Py_ssize_t)n;
    if (error) PyErr_Format(PyExc_TypeError, "PyBullet's getJointStates: expected %zu joints", n);
    for (size_t j = 0; j < n && !error; j++) {
        PyObject *joint = PyTuple_GET_ITEM(states, (Py_ssize_t)j);
        error = item(joint, 0, &L->state[j], "getJointStates") ||
                item(joint, 1, &L->state[n + j], "getJointStates");
    }
    Py_DECREF(states);
    return error ? -1 : 0;
}

/* Each solid obstacle's contact force (N, the normal forces of the step's contact points
 * summed in their order) into its column of `row`. */
static int read_contacts(Loop *L, const Calls *c, double *row) {
    for (Py_ssize_t o = 0; o < PyTuple_GET_SIZE(c->contacts); o++) {
        PyObject *read = PyTuple_GET_ITEM(c->contacts, o);
        if (read == Py_None) continue; /* not solid */
        PyObject *points = PyObject_Call(read, c->no_arguments, NULL);
        if (points == NULL) return -1;
        double sum = 0.0, force;
        int error = !PyTuple_Check(points);
        if (error) PyErr_SetString(PyExc_TypeError, "PyBullet's getContactPoints: no tuple");
        for (Py_ssize_t p = 0; !error && p < PyTuple_GET_SIZE(points); p++) {
            error = item(PyTuple_GET_ITEM(points, p), 9, &force, "getContactPoints");
            sum += force;
        }
        Py_DECREF(points);
        if (error) return -1;
        row[L->row.contact + (size_t)o] = sum;
        L->contact_reads++;
    }
    return 0;
}

/* 1 if a stopping signal came (its handler run now), 0 if not, -1 if the handler raised. */
static int stop_requested(const Calls *c) {
    if (PyErr_CheckSignals() < 0) return -1;
    PyObject *signum = PyObject_GetAttr(c->stop, c->signum);
    if (signum == NULL) return -1;
    int stop = PyObject_IsTrue(signum);
    Py_DECREF(signum);
    return stop;
}

/* The plant's side of step k: the torque applied, the step, its state and contacts read. */
static int step_plant(Loop *L, const Calls *c, long long k, size_t b, double *row) {
    if (set_torques(L, c)) return -1;
    if (c->before_step != Py_None) {
        PyObject *result = PyObject_CallFunction(c->before_step, "L", k);
        if (result == NULL) return -1;
        Py_DECREF(result);
    }
    if (call(c->step_simulation, c->no_arguments, NULL)) return -1;
    if (c->after_step != Py_None && call(c->after_step, c->no_arguments, NULL)) return -1;
    if (read_state(L, c)) return -1;
    if (L->jacobi && loop_exchange(L, k, L->paused[b], row)) return 1;
    return loop_near(L, b) ? read_contacts(L, c, row) : 0;
}

/* Steps first + b onward (rows b .. b + n - 1 of the block of loop_inputs), a row each into
 * `rows` (n, width). `calls`: (set_torques, its keywords, step_simulation, joint_states,
 * contact reads (one per obstacle, None if not solid), before_step(k) or None, after_step()
 * or None, the run's StopRequest). At step 0 the start state is read first. It ends before
 * a step with EVENT_BEFORE (but the first) or a stopping signal, after a step with
 * EVENT_AFTER, at a refusal or a torque that is not finite (`ended` says which; that step
 * not done). Returns the steps done, or -1 with Python's exception set (PyBullet's, a
 * signal handler's). */
long long loop_pybullet_steps(Loop *L, PyObject *calls, long long first, size_t b, size_t n,
                              double *rows) {
    Calls c;
    if (!PyArg_ParseTuple(calls, "OO!OOO!OOO", &c.set_torques, &PyDict_Type,
                          &c.torque_keywords, &c.step_simulation, &c.joint_states,
                          &PyTuple_Type, &c.contacts, &c.before_step, &c.after_step, &c.stop))
        return -1;
    if (PyTuple_GET_SIZE(c.contacts) > (Py_ssize_t)L->row.n_contact) {
        PyErr_SetString(PyExc_ValueError, "loop_pybullet_steps: more obstacles than columns");
        return -1;
    }
    c.no_arguments = PyTuple_New(0);
    c.forces = PyUnicode_InternFromString("forces");
    c.signum = PyUnicode_InternFromString("signum");
    long long done = -1;
    if (c.no_arguments == NULL || c.forces == NULL || c.signum == NULL) goto out;
    if (first + (long long)b == 0 && read_state(L, &c)) goto out;
    L->ended = ENDED_EVENT;
    L->clipped_steps = 0;
    for (done = 0; done < (long long)n; done++, b++) {
        if (done > 0) {
            int stop = L->events[b] & EVENT_BEFORE ? 0 : stop_requested(&c);
            if (stop < 0) goto raised;
            if (stop) L->ended = ENDED_STOP;
            if (stop || L->events[b] & EVENT_BEFORE) break;
        }
        long long k = first + (long long)b;
        int clipped = loop_pybullet(L, k, b, rows + done * (long long)L->row.width);
        if (clipped < 0) {
            L->ended = clipped == -1 ? ENDED_FAILED : ENDED_NOT_FINITE;
            break;
        }
        L->clipped_steps += clipped;
        int status = step_plant(L, &c, k, b, rows + done * (long long)L->row.width);
        if (status < 0) goto raised;
        if (status > 0) {
            L->ended = ENDED_FAILED;
            break;
        }
        if (L->events[b] & EVENT_AFTER) {
            done++;
            break;
        }
    }
    goto out;
raised:
    done = -1;
out:
    Py_XDECREF(c.no_arguments);
    Py_XDECREF(c.forces);
    Py_XDECREF(c.signum);
    return done;
}
