// Guarded MuJoCo calls.
//
// MuJoCo reports fatal errors through mju_error, whose default handler prints "Press Enter to
// exit" and waits on stdin, then exits. A handler may not simply return either: the engine would
// go on with a half-done computation. Rust cannot unwind through C frames, so the handler jumps
// back (longjmp) to the guarded C function that made the call, which returns 1 with the message.
// Only C frames lie between setjmp and longjmp. The jump may leak the engine's scratch state, so
// the Rust side resets an mjData after a failed step.
//
// An error raised outside any guard (a bug in this crate) prints the message and aborts, so no
// MuJoCo call can block or end the process silently.

#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#define M3_MESSAGE_SIZE 1000

static _Thread_local jmp_buf* active_guard = NULL;
static _Thread_local char error_message[M3_MESSAGE_SIZE];
static _Thread_local char warning_message[M3_MESSAGE_SIZE];
static _Thread_local unsigned long warning_count = 0;

static void copy_message(char* dst, const char* msg) {
  strncpy(dst, msg ? msg : "(no message)", M3_MESSAGE_SIZE - 1);
  dst[M3_MESSAGE_SIZE - 1] = '\0';
  // MuJoCo's messages sometimes end in a newline; callers print them on one line.
  size_t n = strlen(dst);
  while (n > 0 && (dst[n - 1] == '\n' || dst[n - 1] == '\r')) dst[--n] = '\0';
}

static void on_error(const char* msg) {
  copy_message(error_message, msg);
  if (active_guard) longjmp(*active_guard, 1);
  fprintf(stderr, "MuJoCo fatal error outside a guarded call: %s\n", error_message);
  abort();
}

static void on_warning(const char* msg) {
  copy_message(warning_message, msg);
  warning_count++;
}

// Contact filter: MuJoCo 2.2's own rules (bodies welded together never touch; a body does not
// touch its parent unless one of them is welded to the world, or the model disables the parent
// filter; contype/conaffinity bitmasks), plus one per-simulation rule. A model with two user
// numbers (<size nuserdata="2"/>) names in them, per mjData, a held body and a robot's root body
// (each id + 1, 0 for none): the held body then does not touch the robot that holds it. MuJoCo 2.2
// keeps contype in the shared mjModel, so this is the one place a per-environment grasp can
// switch collisions off.
static int contact_filter(const mjModel* m, mjData* d, int g1, int g2) {
  int b1 = m->geom_bodyid[g1], b2 = m->geom_bodyid[g2];
  int w1 = m->body_weldid[b1], w2 = m->body_weldid[b2];
  if (w1 == w2) return 1;
  int p1 = m->body_weldid[m->body_parentid[w1]], p2 = m->body_weldid[m->body_parentid[w2]];
  if (!(m->opt.disableflags & mjDSBL_FILTERPARENT) && w1 && w2 && (w1 == p2 || w2 == p1)) return 1;
  if (!((m->geom_contype[g1] & m->geom_conaffinity[g2]) || (m->geom_contype[g2] & m->geom_conaffinity[g1]))) {
    return 1;
  }
  if (m->nuserdata >= 2) {
    int held = (int)d->userdata[0] - 1, robot = (int)d->userdata[1] - 1;
    if (held >= 0 && robot >= 0) {
      int r1 = m->body_rootid[b1], r2 = m->body_rootid[b2];
      if ((b1 == held && r2 == robot) || (b2 == held && r1 == robot)) return 1;
    }
  }
  return 0;
}

void m3_install_handlers(void) {
  mju_user_error = on_error;
  mju_user_warning = on_warning;
  mjcb_contactfilter = contact_filter;
}

const char* m3_last_error(void) { return error_message; }
const char* m3_last_warning(void) { return warning_message; }
unsigned long m3_warning_count(void) { return warning_count; }

// Runs CALL under a guard: returns 0 when it finished, 1 when MuJoCo raised an error.
#define GUARDED(CALL)                      \
  jmp_buf here;                            \
  jmp_buf* volatile outer = active_guard;  \
  if (setjmp(here)) {                      \
    active_guard = outer;                  \
    return 1;                              \
  }                                        \
  active_guard = &here;                    \
  CALL;                                    \
  active_guard = outer;                    \
  return 0;

int m3_load_xml(const char* filename, const mjVFS* vfs, char* error, int error_size,
                mjModel** out) {
  GUARDED(*out = mj_loadXML(filename, vfs, error, error_size))
}

int m3_make_data(const mjModel* m, mjData** out) { GUARDED(*out = mj_makeData(m)) }
int m3_step(const mjModel* m, mjData* d) { GUARDED(mj_step(m, d)) }
int m3_forward(const mjModel* m, mjData* d) { GUARDED(mj_forward(m, d)) }
int m3_kinematics(const mjModel* m, mjData* d) {
  GUARDED(mj_kinematics(m, d); mj_comPos(m, d); mj_camlight(m, d))
}
int m3_reset_data(const mjModel* m, mjData* d) { GUARDED(mj_resetData(m, d)) }

int m3_make_context(const mjModel* m, mjrContext* con, int fontscale) {
  GUARDED(mjr_makeContext(m, con, fontscale))
}

int m3_make_scene(const mjModel* m, mjvScene* scn, int maxgeom) {
  GUARDED(mjv_makeScene(m, scn, maxgeom))
}

int m3_update_scene(const mjModel* m, mjData* d, const mjvOption* opt, mjvCamera* cam,
                    mjvScene* scn) {
  GUARDED(mjv_updateScene(m, d, opt, NULL, cam, mjCAT_ALL, scn))
}

int m3_update_camera(const mjModel* m, mjData* d, mjvCamera* cam, mjvScene* scn) {
  GUARDED(mjv_updateCamera(m, d, cam, scn))
}

// Draws and waits for the drawing to finish (glFinish), so that the read-back after it is only
// the copy: the two can be timed apart.
int m3_draw(mjrRect viewport, mjvScene* scn, const mjrContext* con) {
  GUARDED(mjr_setBuffer(mjFB_OFFSCREEN, (mjrContext*)con); mjr_render(viewport, scn, con);
          mjr_finish())
}

int m3_read_pixels(unsigned char* rgb, float* depth, mjrRect viewport, const mjrContext* con) {
  GUARDED(mjr_readPixels(rgb, depth, viewport, con))
}
