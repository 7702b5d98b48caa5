/*
 * tmpnav_plugin.h - the stable C ABI of tmpnav motion-cost plugins, version 1.4.
 *
 * A plugin is a shared object exporting one function:
 *
 *     const tmpnav_plugin_table *tmpnav_plugin_v1(void);
 *
 * which returns a pointer to a static table (constants, then entry points). The host
 * checks the ABI version and every struct size in the table before it calls anything,
 * so a plugin compiled against another version of this header is refused with a message
 * instead of being called into undefined behaviour.
 *
 * Build (C99; -lm for the maths library most cost functions need):
 *
 *     cc -std=c99 -O2 -shared -fPIC -I path/to/crates/abi/include my_plugin.c \
 *        -o libmy_plugin.so -lm
 *
 * Names. `tmpnav --plugin NAME` loads the file libNAME.so (a '-' in NAME is also tried
 * as '_') from TMPNAV_PLUGIN_PATH, beside the tmpnav executable, or the workspace's
 * target/ directories; --plugin also takes a path. The table's `name` is how the plugin
 * calls itself in messages, plan.json and `tmpnav plugins` (which shows both); it does
 * not select anything, so keep it equal to the file's NAME unless you have a reason.
 *
 * Fluent names. The names fluents() returns must be the domain's, in lower case: every
 * indirect fluent a function without parameters (e.g. (external), (bound)), the trigger a
 * function the navigation actions increase (e.g. (triggered ?from ?to)). A name the
 * domain does not have is refused before planning, naming it and the domain's candidates.
 *
 * Self-moves. A domain may allow an action whose trigger has from == to (the office
 * domain's (goto_region r x x), as the paper prints it). The planner does not remove them:
 * it cannot know that a self-move is useless for your cost (it may relocalise the robot).
 * If your evaluate() returns cost 0 for a self-move but a new state (e.g. a move counter),
 * every self-move is a new zero-cost search node and A* can expand without end. Give
 * self-moves a positive cost, or implement dominates() / state_key() so that the new
 * state is recognised as no better, or forbid them in your domain with
 * (at start (not (= ?from ?to))).
 *
 * Versions. TMPNAV_ABI_MAJOR and TMPNAV_ABI_MINOR below are what this header builds; the
 * table's first two fields say which version a plugin was built for, and its third the
 * table's size. The rules a host follows (tmpnav's does):
 *   - It reads a table of its own major and of any minor up to its own: a 1.4 host runs
 *     1.0, 1.1, 1.2, 1.3 and 1.4 plugins unchanged. A newer minor (1.5 on a 1.4 host)
 *     is refused with a message naming both versions ("ABI version 1.5 is too new: this
 *     tmpnav supports ABI 1.0 to 1.4").
 *   - A different major is refused the same way; a new major also has a new entry
 *     symbol (tmpnav_plugin_v2), so a v1 host does not even find it.
 *   - A table of minor m has exactly the size of minor m's table; size_of_table and
 *     every size_of_* field the table of minor m has are checked against the host's
 *     view, and any difference is refused naming the struct. Entries added after minor
 *     m are absent: a 1.0 table (exactly 1.0's size) is read as 1.0, its calls answered
 *     through evaluate() alone; a 1.1 table (exactly 1.1's size, shorter than 1.2's) is
 *     read as 1.1, its 1.2 entries absent, so no call of it is planned stepwise; a 1.2
 *     table (exactly 1.2's size) is read as 1.2, without dominance bounds; a 1.3 table
 *     (exactly 1.3's size) is read as 1.3, and evaluate_step_family is never called.
 *   - A later minor only appends fields to the end of the table and adds new structs;
 *     it never changes a field or struct an earlier minor has.
 * Source compatibility: compiling against this header builds a 1.4 table, which must
 * fill the 1.1, 1.2, 1.3 and 1.4 sizes: put TMPNAV_PLUGIN_TABLE_SIZES_1_1 after
 * free_motion_plan (then evaluate_alternatives, free_answer_set and dominance_key, or
 * NULL), TMPNAV_PLUGIN_TABLE_SIZES_1_2 after dominance_key (then evaluate_steps and
 * free_step_set, or NULL), and TMPNAV_PLUGIN_TABLE_SIZES_1_3 after free_step_set (then
 * dominance_bounds, or NULL), and TMPNAV_PLUGIN_TABLE_SIZES_1_4 after dominance_bounds
 * (then evaluate_step_family and free_step_family, or NULL). A 1.1 source gains the 1.2
 * part by adding "TMPNAV_PLUGIN_TABLE_SIZES_1_2, NULL, NULL" at the end of its table, a
 * 1.2 source the 1.3 part by adding "TMPNAV_PLUGIN_TABLE_SIZES_1_3, NULL", a 1.3 source
 * the 1.4 part by adding "TMPNAV_PLUGIN_TABLE_SIZES_1_4, NULL, NULL"; recompiled without
 * them, the missing size words are zero-initialised and the host refuses the table,
 * naming the macro. A plugin compiled against the 1.0, 1.1, 1.2 or 1.3 header keeps
 * working without being recompiled.
 *
 * What 1.1 adds: alternatives. evaluate_alternatives() may answer one call with several
 * outcomes (tmpnav_alternative), each with its own indirect values, feasibility,
 * successor state and motion plan; the task planner makes every feasible one a successor
 * of the action, and its optimum is over all of them. Without evaluate_alternatives the
 * one answer of evaluate() is the only alternative.
 *
 * What 1.2 adds: stepwise actions. evaluate_steps() may answer a call with the next steps
 * of its action (tmpnav_step; for a navigation action, one roadmap edge further) instead
 * of its outcomes, so that the task search explores the action step by step instead of
 * the plugin searching all of it per call. The call's state is the state the action
 * starts from, or the state of an in-progress step this plugin returned for the same
 * call (same action and arguments). The host makes every feasible step a search node: a
 * finished step applies the action with the step's values (its end effects read them);
 * a step in progress is a node whose only successors are the next steps of the same call,
 * from the step's state, and which is compared with other in-progress nodes of the same
 * facts and action through dominance_key() and dominates(). The weighted cost of the
 * values (the request's weights) is the cost so far and never decreases from a step to
 * the next; remaining_bound bounds what is still to come from below (admissibly: the
 * search's heuristic counts on it; INFINITY where the action cannot end from there). The
 * host shares a walk in progress among the calls of one action from one start that differ
 * in their target, and among starts whose actions end alike (the office's goto_region
 * towards c6 from s and from c4): it asks the steps of an in-progress state under any of
 * those calls, so the steps in progress (their states and values) must not depend on the
 * call's arguments; only which steps finish, their values and the remaining bounds may,
 * and those only through what the action's end depends on (its target): calls of actions
 * that end alike must answer an in-progress state alike, since the host keeps one walk
 * for them all (it checks that the steps in progress agree, and keeps what a walk needs
 * of its start in its state). A plan records a step by its position among the steps of its kind (in progress,
 * or finished) answered from its state. The same call gives the same steps in the same
 * order, with or without motion plans asked for. With want_motion_plans each step
 * carries the motion of that step alone, which the host concatenates along the plan. A
 * plugin that answers a call stepwise (stepwise = 1) answers every in-progress state of
 * it stepwise; one that answers stepwise = 0 sends the host to evaluate_alternatives()
 * or evaluate() for that call. Without evaluate_steps no call is stepwise.
 *
 * What 1.3 adds: dominance bounds. dominance_bounds() answers a state with n numbers lo[]
 * and n numbers hi[] that bound dominates() from outside: for states a and b whose
 * bounds have the same n, dominates(a, b) may answer TMPNAV_VERDICT_YES only if
 * lo_a[i] <= hi_b[i] for every i < n, and answers TMPNAV_VERDICT_NO (not UNKNOWN, not an
 * error) whenever lo_a[i] > hi_b[i] for some i. A host keeps each stored state's bounds
 * in contiguous memory and takes the verdict NO for a pair they rule out, without calling
 * dominates(): most pairs cost a few comparisons instead of a call. The rules:
 *   - n may be 0: no bounds for that state (every pair with it is asked).
 *   - A host compares bounds only when both states have the same n; a pair of different
 *     n (or with n 0) is asked of dominates() as without bounds.
 *   - Every number is a non-NaN double (infinities are allowed); NaN is refused.
 *   - The promise must hold for every pair the host may ask: every two states of equal
 *     dominance_key(), in progress or finished.
 *   - The bounds are a pure function of the state: the same state gives the same numbers.
 * Without dominance_bounds the host asks dominates() for every pair, as under 1.2.
 *
 * What 1.4 adds: step families. The host shares a walk in progress among the calls of
 * one action from one state that differ in their target (above), and asks each of them
 * for its steps: n calls answer the same steps in progress n times. evaluate_step_family()
 * answers n such calls (same action, same state bytes; their args and trigger_args
 * differ) at once, in a tmpnav_step_family: the steps in progress once (values, state,
 * motion plan), with one remaining bound per call for each of them, and per call its
 * finished steps. It stands for the n answers of evaluate_steps(), which it must equal:
 * call c's steps in progress are the walks, in order, each with bound
 * bounds[c * n_walks + w]; its finished steps are its finished_counts[c] entries of
 * finished (those of calls 0..c-1 first), in order. The host asks it only for calls
 * evaluate_steps() has answered stepwise, and checks what evaluate_steps' answers are
 * checked for, per call, plus the lengths: n_counts == n_calls, n_bounds == n_calls *
 * n_walks, the counts summing to n_finished, every walk unfinished and every finished
 * step finished. stepwise = 0 (everything else zero) sends the host to evaluate_steps()
 * for each call. Without evaluate_step_family the host asks evaluate_steps() per call, as
 * under 1.3.
 *
 * These types are the C view of the Rust crate tmpnav-abi (module ffi); a test compiles
 * this header and compares every sizeof and offsetof with the Rust side, and others
 * compile copies of the 1.0, 1.1, 1.2 and 1.3 headers and compare them with the frozen
 * 1.0, 1.1, 1.2 and 1.3 tables (ffi::v1_0, ffi::v1_1, ffi::v1_2, ffi::v1_3).
 *
 * Ownership, used on every pointer below:
 *   host-owned        allocated by the host, valid for the duration of the one call it
 *                     is passed to; copy what you keep.
 *   plugin-owned,     allocated by the plugin and handed to the host, which releases it
 *   freed by host     exactly once with the matching free function of the table
 *                     (free_buffer, free_error, free_motion_plan, free_answer_set,
 *                     free_step_set, free_step_family).
 *   plugin-owned,     valid until the library is unloaded (static) or until
 *   static/context    destroy(ctx) (context); the host never frees it.
 *
 * Every fallible entry point returns TMPNAV_OK or TMPNAV_ERROR. On error it may set
 * *error_out to a NUL-terminated message (plugin-owned, freed by the host with
 * free_error); error_out is never NULL. An error is a fault: the planner stops and reports
 * it. An infeasible answer (feasible = 0) is not an error.
 *
 * The planner's guarantees: the plugin is a pure function of the call it receives (what
 * it must remember travels in the attachment state, an opaque byte buffer the planner
 * stores per search node), so calls may come in any order and be cached. Unless flags has
 * TMPNAV_FLAG_THREAD_SAFE, the host never calls one context from two threads at once.
 * All strings are NUL-terminated UTF-8.
 */
#ifndef TMPNAV_PLUGIN_H
#define TMPNAV_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TMPNAV_ABI_MAJOR 1u
#define TMPNAV_ABI_MINOR 4u

/* Name of the entry symbol, for hosts that look it up with dlsym. */
#define TMPNAV_PLUGIN_ENTRY_SYMBOL "tmpnav_plugin_v1"

#define TMPNAV_OK 0
#define TMPNAV_ERROR 1

/* Bit of tmpnav_plugin_table.flags: calls on one context may run concurrently. */
#define TMPNAV_FLAG_THREAD_SAFE 1u

/* tmpnav_waypoint.node when the waypoint is not a roadmap node. */
#define TMPNAV_NO_NODE UINT64_MAX

/* Verdicts of dominates(). */
#define TMPNAV_VERDICT_NO 0
#define TMPNAV_VERDICT_YES 1
#define TMPNAV_VERDICT_UNKNOWN (-1)

/* One key=value parameter given to create(). */
typedef struct tmpnav_param {
    const char *key;   /* host-owned, valid during create() */
    const char *value; /* host-owned, valid during create() */
} tmpnav_param;

/* A byte buffer from the plugin to the host (an attachment state, a key). */
typedef struct tmpnav_buffer {
    uint8_t *data; /* plugin-owned, freed by host: free_buffer(data, len) unless NULL;
                      NULL only with len == 0 */
    size_t len;
} tmpnav_buffer;

/* The fluents a context writes and reads, filled by fluents(). */
typedef struct tmpnav_fluents {
    const char *const *indirect; /* plugin-owned, context lifetime: n_indirect names */
    size_t n_indirect;           /* at least 1 */
    const char *trigger;         /* plugin-owned, context lifetime */
} tmpnav_fluents;

/* One request: a grounded action applied in a search node. */
typedef struct tmpnav_call {
    const char *action;             /* host-owned, valid during the call */
    const char *const *args;        /* host-owned: n_args object names */
    size_t n_args;
    const char *const *trigger_args; /* host-owned: the trigger fluent's arguments
                                        (from, to) */
    size_t n_trigger_args;
    const uint8_t *state;           /* host-owned: the node's attachment state; NULL
                                       whenever state_len is 0 (always in
                                       lower_bound(), and for empty states) */
    size_t state_len;
    uint8_t is_heuristic;           /* 1: only guides the heuristic */
} tmpnav_call;

/* The answer to evaluate(). */
typedef struct tmpnav_answer {
    double *values;      /* host-owned, n_values entries pre-filled with NaN; write one
                            value per indirect fluent, in fluents() order; finite and
                            non-negative when feasible */
    size_t n_values;     /* set by the host: equals tmpnav_fluents.n_indirect */
    tmpnav_buffer state; /* set by the plugin: the successor's state (plugin-owned, freed
                            by host); set it even when infeasible */
    uint8_t feasible;    /* set by the plugin: 1 feasible, 0 not */
} tmpnav_answer;

/* One waypoint of a motion plan. */
typedef struct tmpnav_waypoint {
    double pose[3];        /* x, y (m), theta (rad) */
    double covariance[9];  /* row-major 3x3 */
    uint64_t node;         /* roadmap node id or TMPNAV_NO_NODE */
} tmpnav_waypoint;

/* The motion plan behind an answer, filled by motion_plan(). The struct itself is
   host-owned; what it points to is plugin-owned and released by the host with
   free_motion_plan(plan). */
typedef struct tmpnav_motion_plan {
    char *instantiation;        /* chosen goal instantiation label, e.g. "c4#2" */
    tmpnav_waypoint *waypoints; /* n_waypoints entries, start and goal included */
    size_t n_waypoints;
} tmpnav_motion_plan;

/* ABI 1.1. What the host asks of evaluate_alternatives() besides the call. The weighted
   cost of an alternative is sum_i cost_weights[i] * values[i]: what taking it adds to the
   plan's metric through the indirect fluents. */
typedef struct tmpnav_request {
    const double *cost_weights; /* host-owned, valid during the call: n_weights entries,
                                   one per indirect fluent in fluents() order; NULL with
                                   n_weights 0 when the host cannot weigh the values (then
                                   floor is 0 and ceiling INFINITY) */
    size_t n_weights;           /* 0 or tmpnav_fluents.n_indirect */
    double floor;               /* alternatives of weighted cost below floor may be left
                                   out: the host has them from an earlier answer set of
                                   the same call (it passes that set's omitted_bound);
                                   0 asks from the cheapest */
    double ceiling;             /* alternatives of weighted cost above ceiling may be left
                                   out (the host will not use them); INFINITY: none may */
    uint8_t want_motion_plans;  /* 1: fill every alternative's motion_plan (the host shows
                                   it); 0: motion plans may be left empty (the search).
                                   It must not change which alternatives are returned,
                                   their order or their values: the host asks the search's
                                   call again with 1 to show the alternative a plan took */
} tmpnav_request;

/* ABI 1.1. One outcome of an action, an element of a tmpnav_answer_set. Everything it
   points to belongs to the set and is released with it by free_answer_set(). */
typedef struct tmpnav_alternative {
    double *values;                 /* plugin-owned (released with the set): n_values
                                       doubles, one per indirect fluent in fluents()
                                       order; finite and non-negative when feasible */
    size_t n_values;                /* must equal tmpnav_fluents.n_indirect */
    tmpnav_buffer state;            /* the successor's state: plugin-owned, released with
                                       the set (NOT with free_buffer); NULL only with
                                       len 0 */
    tmpnav_motion_plan motion_plan; /* plugin-owned, released with the set (NOT with
                                       free_motion_plan); all NULL/0 when the request did
                                       not ask for motion plans or there is none */
    uint8_t feasible;               /* 1 feasible, 0 not (the host skips it) */
} tmpnav_alternative;

/* ABI 1.1. The answer to evaluate_alternatives(). The struct itself is host-owned and
   zeroed by the host; what it points to is plugin-owned and released by the host exactly
   once with free_answer_set(set), also after an error return. */
typedef struct tmpnav_answer_set {
    tmpnav_alternative *alternatives; /* plugin-owned: n_alternatives entries; none (or
                                         none feasible) means the action is infeasible
                                         from this state */
    size_t n_alternatives;
    double omitted_bound;             /* a lower bound on the weighted cost of every
                                         alternative of this call that is not in the set;
                                         INFINITY when none was left out; never below the
                                         request's floor */
    uint8_t complete;                 /* 1: nothing of weighted cost >= floor was left out
                                         (omitted_bound is then INFINITY) */
    void *plugin_data;                /* plugin-owned, opaque: for free_answer_set's
                                         bookkeeping; the host never reads it */
} tmpnav_answer_set;

/* ABI 1.2. One step of an action the plugin plans stepwise (see evaluate_steps). */
typedef struct tmpnav_step {
    tmpnav_alternative outcome;  /* values, state, motion plan and feasibility, as an
                                    alternative's (released with the set): finished: the
                                    values the action's end effects read and the
                                    successor's state; in progress: the values so far
                                    (their weighted cost never decreases from a step to
                                    the next) and the state the action continues from.
                                    With want_motion_plans, the motion of this step alone */
    double remaining_bound;      /* admissible lower bound on the weighted cost (request's
                                    weights) the action still adds after this step; 0
                                    when finished; non-negative, INFINITY where the
                                    action cannot end from there */
    uint8_t finished;            /* 1: the action ends with this step; 0: it continues
                                    from outcome.state */
} tmpnav_step;

/* ABI 1.2. The answer to evaluate_steps(). Host-owned struct, zeroed by the host; what it
   points to is plugin-owned and released by the host exactly once with
   free_step_set(set), also after an error. */
typedef struct tmpnav_step_set {
    tmpnav_step *steps;   /* plugin-owned: n_steps entries */
    size_t n_steps;
    uint8_t stepwise;     /* 1: the call is answered stepwise (steps may be empty: no step
                             is possible); 0: not stepwise (n_steps 0): the host asks
                             evaluate_alternatives()/evaluate() */
    void *plugin_data;    /* plugin-owned, opaque: for free_step_set's bookkeeping; the
                             host never reads it */
} tmpnav_step_set;

/* ABI 1.4. The answer to evaluate_step_family(): the steps of n_calls calls of one action
   from one state (see "What 1.4 adds" above). Host-owned struct, zeroed by the host; what
   it points to is plugin-owned and released by the host exactly once with
   free_step_family(family), also after an error. */
typedef struct tmpnav_step_family {
    tmpnav_step *walks;       /* plugin-owned: n_walks steps in progress (finished = 0),
                                 the same for every call; their remaining_bound is not
                                 read (bounds has one per call) */
    size_t n_walks;
    double *bounds;           /* plugin-owned: n_bounds = n_calls * n_walks doubles,
                                 row-major by call: bounds[c * n_walks + w] is walk w's
                                 remaining_bound under call c (non-negative; INFINITY
                                 where that call's action cannot end from there) */
    size_t n_bounds;
    tmpnav_step *finished;    /* plugin-owned: n_finished finished steps (finished = 1,
                                 remaining_bound 0) of every call, call 0's first */
    size_t n_finished;
    size_t *finished_counts;  /* plugin-owned: n_counts = n_calls entries, how many of
                                 finished belong to each call, in call order (summing to
                                 n_finished) */
    size_t n_counts;
    uint8_t stepwise;         /* 1: answered as a family; 0: not (every count 0, every
                                 pointer NULL): the host asks evaluate_steps() per call */
    void *plugin_data;        /* plugin-owned, opaque: for free_step_family's bookkeeping;
                                 the host never reads it */
} tmpnav_step_family;

/* The table returned by tmpnav_plugin_v1(): plugin-owned, static. */
typedef struct tmpnav_plugin_table {
    uint32_t abi_major;           /* TMPNAV_ABI_MAJOR; first field in every version */
    uint32_t abi_minor;           /* TMPNAV_ABI_MINOR; second field in every version */
    uint32_t size_of_table;       /* sizeof(tmpnav_plugin_table) */
    uint32_t size_of_param;       /* sizeof(tmpnav_param) */
    uint32_t size_of_buffer;      /* sizeof(tmpnav_buffer) */
    uint32_t size_of_fluents;     /* sizeof(tmpnav_fluents) */
    uint32_t size_of_call;        /* sizeof(tmpnav_call) */
    uint32_t size_of_answer;      /* sizeof(tmpnav_answer) */
    uint32_t size_of_waypoint;    /* sizeof(tmpnav_waypoint) */
    uint32_t size_of_motion_plan; /* sizeof(tmpnav_motion_plan) */
    uint32_t flags;               /* TMPNAV_FLAG_* bits */
    uint32_t reserved;            /* 0 */
    const char *name;             /* static: how the plugin calls itself (--plugin
                                     selects the file, see Names above) */
    const char *version;          /* static */
    const char *description;      /* static, one line */

    /* Required. Build a context from the parameters (host-owned array of n_params) and
       the scenario text (host-owned, scenario_len bytes plus a terminating NUL). On
       success store the context in *ctx_out. Without --scenario the scenario text is
       the empty string (scenario_len 0, never NULL).
       Parameters are the user's --param key=value pairs, then the host's own, whose keys
       begin with "tmpnav." (reserved: a user cannot pass them; accept and ignore those
       you do not use, as later versions may add more):
         tmpnav.scenario_path  the scenario file as given on the command line (relative
                               to the working directory, which the plugin shares)
         tmpnav.scenario_dir   its directory ("." for a bare file name): resolve the
                               scenario's relative paths, e.g. an occupancy map, here
         tmpnav.threads        the thread count the user gave with --threads (a whole
                               number >= 1): use at most that many threads of your own
         tmpnav.step_slack     (1.2) the relative cost slack s >= 0 the host's task search
                               grants the dominance of walks in progress (a stored walk
                               prunes one that costs at least 1/(1+s) of it) and accounts
                               for in what it claims; a plugin may relax its own dominates()
                               of in-progress states by as much. Absent: the host compares
                               costs exactly, and dominates() must be exact too
       The first two are absent without --scenario, threads without --threads, step_slack
       when the host grants none. */
    int32_t (*create)(const tmpnav_param *params, size_t n_params, const char *scenario,
                      size_t scenario_len, void **ctx_out, char **error_out);
    /* Required. Release a context; called once, after every other call on it. */
    void (*destroy)(void *ctx);
    /* Required. Fill *out (host-owned) with the fluent names; called once after
       create(). */
    int32_t (*fluents)(void *ctx, tmpnav_fluents *out, char **error_out);
    /* Required. The attachment state of the initial search node, into *state_out. */
    int32_t (*initial_state)(void *ctx, tmpnav_buffer *state_out, char **error_out);
    /* Required. Answer one call into *answer (host-owned, see tmpnav_answer). */
    int32_t (*evaluate)(void *ctx, const tmpnav_call *call, tmpnav_answer *answer,
                        char **error_out);
    /* Optional. A lower bound of each indirect fluent for this action from any state
       (call->state is NULL): write n_values doubles to values_out (host-owned) and set
       *known_out to 1, or set *known_out to 0 when no bound is known. */
    int32_t (*lower_bound)(void *ctx, const tmpnav_call *call, double *values_out,
                           size_t n_values, uint8_t *known_out, char **error_out);
    /* Optional. Whether state a dominates state b (every continuation from a costs no
       more than from b): *verdict_out = TMPNAV_VERDICT_*. States are host-owned. */
    int32_t (*dominates)(void *ctx, const uint8_t *a, size_t a_len, const uint8_t *b,
                         size_t b_len, int32_t *verdict_out, char **error_out);
    /* Optional. A key identifying states the plugin treats as equal, into *key_out.
       NULL: the state bytes themselves are the key. */
    int32_t (*state_key)(void *ctx, const uint8_t *state, size_t state_len,
                         tmpnav_buffer *key_out, char **error_out);
    /* Optional. The motion plan behind evaluate(call): fill *plan_out (host-owned
       struct) and set *has_plan_out to 1, or set *has_plan_out to 0. */
    int32_t (*motion_plan)(void *ctx, const tmpnav_call *call, tmpnav_motion_plan *plan_out,
                           uint8_t *has_plan_out, char **error_out);
    /* Required. Release a tmpnav_buffer's data (len as handed out). */
    void (*free_buffer)(uint8_t *data, size_t len);
    /* Required. Release an error message. */
    void (*free_error)(char *message);
    /* Required when motion_plan is set. Release what *plan points to. */
    void (*free_motion_plan)(tmpnav_motion_plan *plan);

    /* ABI 1.1: absent in a table of minor 0. Fill the four words with
       TMPNAV_PLUGIN_TABLE_SIZES_1_1. */
    uint32_t size_of_request;     /* sizeof(tmpnav_request) */
    uint32_t size_of_alternative; /* sizeof(tmpnav_alternative) */
    uint32_t size_of_answer_set;  /* sizeof(tmpnav_answer_set) */
    uint32_t reserved_1_1;        /* 0 */
    /* Optional (NULL: the host calls evaluate() and takes its answer as the only
       alternative). Answer one call with every outcome into *set_out (host-owned,
       zeroed): see tmpnav_request and tmpnav_answer_set. The call's rules are those of
       evaluate(): a pure function of call and request; the same call and request give the
       same alternatives in the same order (a plan records which one it takes, by
       position). When complete is 0 and omitted_bound is not above the ceiling, the host
       asks again with floor = omitted_bound (it must grow from one answer set to the
       next) until the set is complete or the rest lies above the ceiling. */
    int32_t (*evaluate_alternatives)(void *ctx, const tmpnav_call *call,
                                     const tmpnav_request *request,
                                     tmpnav_answer_set *set_out, char **error_out);
    /* Required when evaluate_alternatives is set. Release everything *set points to (the
       alternatives, their values, states and motion plans), not the struct itself. */
    void (*free_answer_set)(tmpnav_answer_set *set);
    /* Optional (NULL: every state in one class). A key such that dominates(a, b) can be
       TMPNAV_VERDICT_YES only when a's key equals b's: the host asks dominates() only
       between states of equal keys, so that a state is compared with its own class, not
       with every stored state of the same facts (the belief plugins: the roadmap node and
       arrival heading). Into *key_out (plugin-owned, freed by host with free_buffer). */
    int32_t (*dominance_key)(void *ctx, const uint8_t *state, size_t state_len,
                             tmpnav_buffer *key_out, char **error_out);

    /* ABI 1.2: absent in a table of minor 0 or 1. Fill the two words with
       TMPNAV_PLUGIN_TABLE_SIZES_1_2. */
    uint32_t size_of_step;        /* sizeof(tmpnav_step) */
    uint32_t size_of_step_set;    /* sizeof(tmpnav_step_set) */
    /* Optional (NULL: no call is planned stepwise). The next steps of the call's action
       into *set_out (host-owned, zeroed): see "What 1.2 adds" above, tmpnav_step and
       tmpnav_step_set. The request is as for evaluate_alternatives(), but its floor and
       ceiling leave no step out: return every step. Set stepwise = 0 (and no steps) for
       a call the plugin does not plan stepwise. */
    int32_t (*evaluate_steps)(void *ctx, const tmpnav_call *call,
                              const tmpnav_request *request, tmpnav_step_set *set_out,
                              char **error_out);
    /* Required when evaluate_steps is set. Release everything *set points to (the steps,
       their values, states and motion plans), not the struct itself. */
    void (*free_step_set)(tmpnav_step_set *set);

    /* ABI 1.3: absent in a table of minor 0, 1 or 2. Fill the two words with
       TMPNAV_PLUGIN_TABLE_SIZES_1_3. */
    uint32_t size_of_bound;       /* sizeof(double): the element of dominance_bounds' arrays */
    uint32_t reserved_1_3;        /* 0 */
    /* Optional (NULL: no bounds; the host asks dominates() for every pair). Numbers that
       bound dominates() from outside, so that a host can rule out most pairs without
       calling it (see "What 1.3 adds" above): write n <= capacity numbers to lo_out[] and
       to hi_out[] and n to *count_out, such that dominates(a, b) == TMPNAV_VERDICT_YES
       only if lo_a[i] <= hi_b[i] for every i < n (both from this entry, with the same n),
       and dominates(a, b) == TMPNAV_VERDICT_NO whenever lo_a[i] > hi_b[i] for some i.
       state is host-owned (state_len bytes, valid during the call; NULL only with
       state_len 0); lo_out and hi_out are host-owned arrays of capacity doubles each,
       valid during the call (the host reads the first *count_out of each); count_out is
       host-owned. n may be 0 (no bounds for this state); n > capacity, or a NaN among
       the first n numbers, is refused as an error naming dominance_bounds (a plugin that
       has more numbers than capacity must return an error, never truncate: the host
       calls with capacity >= 16). */
    int32_t (*dominance_bounds)(void *ctx, const uint8_t *state, size_t state_len,
                                double *lo_out, double *hi_out, size_t capacity,
                                size_t *count_out, char **error_out);

    /* ABI 1.4: absent in a table of minor 0 to 3. Fill the two words with
       TMPNAV_PLUGIN_TABLE_SIZES_1_4. */
    uint32_t size_of_step_family; /* sizeof(tmpnav_step_family) */
    uint32_t reserved_1_4;        /* 0 */
    /* Optional (NULL: the host asks evaluate_steps() per call). The steps of n_calls >= 1
       calls (host-owned array, valid during the call) of one action from one state bytes,
       each with its request (host-owned array of n_calls, as for evaluate_steps), into
       *family_out (host-owned, zeroed): see "What 1.4 adds" above and
       tmpnav_step_family. */
    int32_t (*evaluate_step_family)(void *ctx, const tmpnav_call *calls, size_t n_calls,
                                    const tmpnav_request *requests,
                                    tmpnav_step_family *family_out, char **error_out);
    /* Required when evaluate_step_family is set. Release everything *family points to
       (the walks, bounds, finished steps and counts, their values, states and motion
       plans), not the struct itself. */
    void (*free_step_family)(tmpnav_step_family *family);
} tmpnav_plugin_table;

/* Marks the entry point exported even when a plugin is built with -fvisibility=hidden. */
#if defined(__GNUC__) || defined(__clang__)
#define TMPNAV_EXPORT __attribute__((visibility("default")))
#else
#define TMPNAV_EXPORT
#endif

/* The entry point every plugin defines. It must not fail: it returns a pointer to a
   static table (or NULL, which the host refuses). */
TMPNAV_EXPORT const tmpnav_plugin_table *tmpnav_plugin_v1(void);

/* Initialise the constant part of a table: use as the first initialisers of a static
   tmpnav_plugin_table, followed by the flags, the strings and the 1.0 entry points, then
   TMPNAV_PLUGIN_TABLE_SIZES_1_1 and the 1.1 entry points, then
   TMPNAV_PLUGIN_TABLE_SIZES_1_2 and the 1.2 entry points, then
   TMPNAV_PLUGIN_TABLE_SIZES_1_3 and the 1.3 entry point, then
   TMPNAV_PLUGIN_TABLE_SIZES_1_4 and the 1.4 entry points. */
#define TMPNAV_PLUGIN_TABLE_HEADER                                                      \
    TMPNAV_ABI_MAJOR, TMPNAV_ABI_MINOR, (uint32_t)sizeof(tmpnav_plugin_table),          \
        (uint32_t)sizeof(tmpnav_param), (uint32_t)sizeof(tmpnav_buffer),                \
        (uint32_t)sizeof(tmpnav_fluents), (uint32_t)sizeof(tmpnav_call),                \
        (uint32_t)sizeof(tmpnav_answer), (uint32_t)sizeof(tmpnav_waypoint),             \
        (uint32_t)sizeof(tmpnav_motion_plan)

/* The 1.1 size words of a table: use right after the free_motion_plan initialiser. */
#define TMPNAV_PLUGIN_TABLE_SIZES_1_1                                                   \
    (uint32_t)sizeof(tmpnav_request), (uint32_t)sizeof(tmpnav_alternative),             \
        (uint32_t)sizeof(tmpnav_answer_set), 0u

/* The 1.2 size words of a table: use right after the dominance_key initialiser. */
#define TMPNAV_PLUGIN_TABLE_SIZES_1_2                                                   \
    (uint32_t)sizeof(tmpnav_step), (uint32_t)sizeof(tmpnav_step_set)

/* The 1.3 size words of a table: use right after the free_step_set initialiser. */
#define TMPNAV_PLUGIN_TABLE_SIZES_1_3 (uint32_t)sizeof(double), 0u

/* The 1.4 size words of a table: use right after the dominance_bounds initialiser. */
#define TMPNAV_PLUGIN_TABLE_SIZES_1_4 (uint32_t)sizeof(tmpnav_step_family), 0u

#ifdef __cplusplus
}
#endif

#endif /* TMPNAV_PLUGIN_H */
