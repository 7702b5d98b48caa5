/*
 * c-euclid: a tmpnav motion-cost plugin in plain C99, using only tmpnav_plugin.h.
 *
 * The cost of a motion is the straight-line distance from where the robot is to the
 * centre (area centroid) of the target region, times an optional `scale`. The robot's
 * position is the attachment state: 16 bytes, two doubles x and y. It starts at the
 * centre of the start region (the region of kind "start", or `start=NAME`).
 *
 * Indirect fluents: `external` (the cost) and `bound` (always 0: this model has no
 * uncertainty). Trigger fluent: `triggered`.
 *
 * The scenario is read from the JSON text the host passes to create(): only
 * regions[].name, regions[].kind and regions[].polygon ([[x, y], ...]) are used; every
 * other value is skipped. Anything that cannot be parsed is an error naming the line and
 * column.
 *
 * Build by hand: gcc -std=c99 -O2 -shared -fPIC -I ../../../crates/abi/include
 *                    c_euclid.c -o libc_euclid.so -lm
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tmpnav_plugin.h"

#define STATE_LEN (2 * sizeof(double))
#define MAX_DEPTH 64

typedef struct region {
    char *name;
    char *kind;
    double cx, cy;
} region;

typedef struct context {
    region *regions;
    size_t n_regions;
    size_t start;
    double scale;
} context;

static const char *const FLUENT_NAMES[] = {"external", "bound"};

/* ---- errors ---------------------------------------------------------------------- */

/* A malloc'd message for *error_out (freed by the host with free_error). */
static char *format_error(const char *fmt, ...) {
    va_list args;
    char *message = malloc(512);
    if (message == NULL) {
        return NULL;
    }
    va_start(args, fmt);
    vsnprintf(message, 512, fmt, args);
    va_end(args);
    return message;
}

static int32_t fail(char **error_out, char *message) {
    if (error_out != NULL) {
        *error_out = message;
    } else {
        free(message);
    }
    return TMPNAV_ERROR;
}

/* ---- a small JSON reader: just enough to find regions, strict about syntax ------- */

typedef struct parser {
    const char *text;
    const char *p;
    const char *end;
    char *error; /* first error, malloc'd */
} parser;

static void location(const parser *ps, const char *at, int *line, int *column) {
    const char *q;
    *line = 1;
    *column = 1;
    for (q = ps->text; q < at && q < ps->end; q++) {
        if (*q == '\n') {
            (*line)++;
            *column = 1;
        } else {
            (*column)++;
        }
    }
}

static int parse_error(parser *ps, const char *what) {
    int line, column;
    if (ps->error == NULL) {
        location(ps, ps->p, &line, &column);
        ps->error = format_error("scenario JSON, line %d, column %d: %s", line, column, what);
    }
    return 0;
}

static void skip_ws(parser *ps) {
    while (ps->p < ps->end &&
           (*ps->p == ' ' || *ps->p == '\t' || *ps->p == '\n' || *ps->p == '\r')) {
        ps->p++;
    }
}

static int expect(parser *ps, char c) {
    char what[32];
    skip_ws(ps);
    if (ps->p < ps->end && *ps->p == c) {
        ps->p++;
        return 1;
    }
    snprintf(what, sizeof what, "expected `%c`", c);
    return parse_error(ps, what);
}

/* Parse a string; store a malloc'd copy in *out when out is not NULL. Escapes are kept
   as written except \" and \\ (names in scenarios are plain identifiers). */
static int parse_string(parser *ps, char **out) {
    const char *start;
    size_t len = 0, i;
    char *copy;
    skip_ws(ps);
    if (ps->p >= ps->end || *ps->p != '"') {
        return parse_error(ps, "expected a string");
    }
    start = ++ps->p;
    while (ps->p < ps->end && *ps->p != '"') {
        if ((unsigned char)*ps->p < 0x20) {
            return parse_error(ps, "control character in a string");
        }
        if (*ps->p == '\\') {
            ps->p++;
            if (ps->p >= ps->end) {
                break;
            }
        }
        ps->p++;
    }
    if (ps->p >= ps->end) {
        return parse_error(ps, "unterminated string");
    }
    if (out != NULL) {
        copy = malloc((size_t)(ps->p - start) + 1);
        if (copy == NULL) {
            return parse_error(ps, "out of memory");
        }
        for (i = 0; start + i < ps->p; i++) {
            if (start[i] == '\\' && (start[i + 1] == '"' || start[i + 1] == '\\')) {
                i++;
            }
            copy[len++] = start[i];
        }
        copy[len] = '\0';
        *out = copy;
    }
    ps->p++; /* closing quote */
    return 1;
}

static int parse_number(parser *ps, double *out) {
    char buffer[64];
    size_t len = 0;
    char *end_of_number;
    skip_ws(ps);
    while (ps->p + len < ps->end && len < sizeof buffer - 1 &&
           strchr("+-0123456789.eE", ps->p[len]) != NULL) {
        buffer[len] = ps->p[len];
        len++;
    }
    buffer[len] = '\0';
    if (len == 0) {
        return parse_error(ps, "expected a number");
    }
    errno = 0;
    *out = strtod(buffer, &end_of_number);
    if (end_of_number != buffer + len || errno == ERANGE || !isfinite(*out)) {
        return parse_error(ps, "malformed number");
    }
    ps->p += len;
    return 1;
}

static int skip_value(parser *ps, int depth);

static int skip_container(parser *ps, char close, int is_object, int depth) {
    ps->p++; /* opening bracket */
    skip_ws(ps);
    if (ps->p < ps->end && *ps->p == close) {
        ps->p++;
        return 1;
    }
    for (;;) {
        if (is_object && (!parse_string(ps, NULL) || !expect(ps, ':'))) {
            return 0;
        }
        if (!skip_value(ps, depth + 1)) {
            return 0;
        }
        skip_ws(ps);
        if (ps->p < ps->end && *ps->p == ',') {
            ps->p++;
            continue;
        }
        return expect(ps, close);
    }
}

static int skip_literal(parser *ps, const char *word) {
    size_t len = strlen(word);
    if ((size_t)(ps->end - ps->p) >= len && memcmp(ps->p, word, len) == 0) {
        ps->p += len;
        return 1;
    }
    return parse_error(ps, "expected a JSON value");
}

static int skip_value(parser *ps, int depth) {
    double ignored;
    if (depth > MAX_DEPTH) {
        return parse_error(ps, "nested too deeply");
    }
    skip_ws(ps);
    if (ps->p >= ps->end) {
        return parse_error(ps, "unexpected end of text");
    }
    switch (*ps->p) {
    case '{':
        return skip_container(ps, '}', 1, depth);
    case '[':
        return skip_container(ps, ']', 0, depth);
    case '"':
        return parse_string(ps, NULL);
    case 't':
        return skip_literal(ps, "true");
    case 'f':
        return skip_literal(ps, "false");
    case 'n':
        return skip_literal(ps, "null");
    default:
        return parse_number(ps, &ignored);
    }
}

/* [[x, y], ...] -> area centroid (vertex mean for a degenerate polygon). */
static int parse_polygon(parser *ps, double *cx, double *cy) {
    double x0 = 0, y0 = 0, px = 0, py = 0, x, y, area2 = 0, sx = 0, sy = 0, mx = 0, my = 0;
    double cross;
    size_t n = 0;
    if (!expect(ps, '[')) {
        return 0;
    }
    skip_ws(ps);
    while (ps->p < ps->end && *ps->p != ']') {
        if (!expect(ps, '[') || !parse_number(ps, &x) || !expect(ps, ',') ||
            !parse_number(ps, &y) || !expect(ps, ']')) {
            return 0;
        }
        if (n == 0) {
            x0 = x;
            y0 = y;
        } else {
            cross = px * y - x * py;
            area2 += cross;
            sx += (px + x) * cross;
            sy += (py + y) * cross;
        }
        mx += x;
        my += y;
        px = x;
        py = y;
        n++;
        skip_ws(ps);
        if (ps->p < ps->end && *ps->p == ',') {
            ps->p++;
            skip_ws(ps);
        } else {
            break;
        }
    }
    if (!expect(ps, ']')) {
        return 0;
    }
    if (n < 3) {
        return parse_error(ps, "a polygon needs at least three points");
    }
    /* Close the polygon: last vertex back to the first. */
    cross = px * y0 - x0 * py;
    area2 += cross;
    sx += (px + x0) * cross;
    sy += (py + y0) * cross;
    if (fabs(area2) > 1e-12) {
        *cx = sx / (3.0 * area2);
        *cy = sy / (3.0 * area2);
    } else {
        *cx = mx / (double)n;
        *cy = my / (double)n;
    }
    return 1;
}

static int parse_region(parser *ps, region *out) {
    char *key = NULL;
    int has_polygon = 0;
    out->name = NULL;
    out->kind = NULL;
    if (!expect(ps, '{')) {
        return 0;
    }
    skip_ws(ps);
    if (ps->p < ps->end && *ps->p == '}') {
        ps->p++;
        return parse_error(ps, "a region needs a name and a polygon");
    }
    for (;;) {
        int ok;
        if (!parse_string(ps, &key) || !expect(ps, ':')) {
            free(key);
            return 0;
        }
        if (strcmp(key, "name") == 0) {
            free(out->name);
            ok = parse_string(ps, &out->name);
        } else if (strcmp(key, "kind") == 0) {
            free(out->kind);
            ok = parse_string(ps, &out->kind);
        } else if (strcmp(key, "polygon") == 0) {
            ok = parse_polygon(ps, &out->cx, &out->cy);
            has_polygon = ok;
        } else {
            ok = skip_value(ps, 2);
        }
        free(key);
        key = NULL;
        if (!ok) {
            return 0;
        }
        skip_ws(ps);
        if (ps->p < ps->end && *ps->p == ',') {
            ps->p++;
            continue;
        }
        if (!expect(ps, '}')) {
            return 0;
        }
        break;
    }
    if (out->name == NULL || !has_polygon) {
        return parse_error(ps, "a region needs a name and a polygon");
    }
    return 1;
}

static void free_regions(region *regions, size_t n) {
    size_t i;
    for (i = 0; i < n; i++) {
        free(regions[i].name);
        free(regions[i].kind);
    }
    free(regions);
}

static int parse_regions(parser *ps, context *ctx) {
    size_t capacity = 0;
    if (!expect(ps, '[')) {
        return 0;
    }
    skip_ws(ps);
    if (ps->p < ps->end && *ps->p == ']') {
        ps->p++;
        return 1;
    }
    for (;;) {
        if (ctx->n_regions == capacity) {
            size_t grown = capacity == 0 ? 16 : 2 * capacity;
            region *bigger = realloc(ctx->regions, grown * sizeof *bigger);
            if (bigger == NULL) {
                return parse_error(ps, "out of memory");
            }
            ctx->regions = bigger;
            capacity = grown;
        }
        if (!parse_region(ps, &ctx->regions[ctx->n_regions])) {
            /* Keep what parse_region allocated reachable for free_regions. */
            ctx->n_regions++;
            return 0;
        }
        ctx->n_regions++;
        skip_ws(ps);
        if (ps->p < ps->end && *ps->p == ',') {
            ps->p++;
            continue;
        }
        return expect(ps, ']');
    }
}

/* The scenario's top-level object: read `regions`, skip the rest. */
static int parse_scenario(parser *ps, context *ctx) {
    char *key = NULL;
    int found = 0;
    if (!expect(ps, '{')) {
        return 0;
    }
    skip_ws(ps);
    if (ps->p < ps->end && *ps->p == '}') {
        ps->p++;
    } else {
        for (;;) {
            int ok;
            if (!parse_string(ps, &key) || !expect(ps, ':')) {
                free(key);
                return 0;
            }
            if (strcmp(key, "regions") == 0) {
                ok = parse_regions(ps, ctx);
                found = 1;
            } else {
                ok = skip_value(ps, 1);
            }
            free(key);
            key = NULL;
            if (!ok) {
                return 0;
            }
            skip_ws(ps);
            if (ps->p < ps->end && *ps->p == ',') {
                ps->p++;
                continue;
            }
            if (!expect(ps, '}')) {
                return 0;
            }
            break;
        }
    }
    skip_ws(ps);
    if (ps->p != ps->end) {
        return parse_error(ps, "text after the scenario object");
    }
    if (!found || ctx->n_regions == 0) {
        return parse_error(ps, "the scenario has no `regions`");
    }
    return 1;
}

/* ---- the plugin ------------------------------------------------------------------ */

static const region *find_region(const context *ctx, const char *name) {
    size_t i;
    for (i = 0; i < ctx->n_regions; i++) {
        if (strcmp(ctx->regions[i].name, name) == 0) {
            return &ctx->regions[i];
        }
    }
    return NULL;
}

static void destroy_context(void *opaque) {
    context *ctx = opaque;
    if (ctx != NULL) {
        free_regions(ctx->regions, ctx->n_regions);
        free(ctx);
    }
}

static int32_t euclid_create(const tmpnav_param *params, size_t n_params, const char *scenario,
                             size_t scenario_len, void **ctx_out, char **error_out) {
    parser ps;
    context *ctx;
    const char *start_name = NULL;
    size_t i;
    ctx = calloc(1, sizeof *ctx);
    if (ctx == NULL) {
        return fail(error_out, format_error("out of memory"));
    }
    ctx->scale = 1.0;
    for (i = 0; i < n_params; i++) {
        if (strcmp(params[i].key, "scale") == 0) {
            char *end;
            errno = 0;
            ctx->scale = strtod(params[i].value, &end);
            if (*params[i].value == '\0' || *end != '\0' || errno == ERANGE ||
                !isfinite(ctx->scale) || ctx->scale <= 0) {
                destroy_context(ctx);
                return fail(error_out, format_error("parameter scale=%s: expected a positive number",
                                                    params[i].value));
            }
        } else if (strcmp(params[i].key, "start") == 0) {
            start_name = params[i].value;
        } else if (strncmp(params[i].key, "tmpnav.", 7) == 0) {
            /* The host's own parameters (scenario path and directory): not needed here. */
        } else {
            char *message = format_error("unknown parameter `%s` (known: scale, start)", params[i].key);
            destroy_context(ctx);
            return fail(error_out, message);
        }
    }
    ps.text = scenario;
    ps.p = scenario;
    ps.end = scenario + scenario_len;
    ps.error = NULL;
    if (!parse_scenario(&ps, ctx)) {
        destroy_context(ctx);
        return fail(error_out, ps.error != NULL ? ps.error : format_error("cannot parse the scenario"));
    }
    ctx->start = ctx->n_regions;
    for (i = 0; i < ctx->n_regions; i++) {
        const region *r = &ctx->regions[i];
        if (start_name != NULL ? strcmp(r->name, start_name) == 0
                               : (r->kind != NULL && strcmp(r->kind, "start") == 0)) {
            ctx->start = i;
            break;
        }
    }
    if (ctx->start == ctx->n_regions) {
        char *message = start_name != NULL
                            ? format_error("parameter start=%s: no such region", start_name)
                            : format_error("no region of kind \"start\" (give start=NAME)");
        destroy_context(ctx);
        return fail(error_out, message);
    }
    *ctx_out = ctx;
    return TMPNAV_OK;
}

static int32_t euclid_fluents(void *opaque, tmpnav_fluents *out, char **error_out) {
    (void)opaque;
    (void)error_out;
    out->indirect = FLUENT_NAMES;
    out->n_indirect = 2;
    out->trigger = "triggered";
    return TMPNAV_OK;
}

static int32_t make_state(double x, double y, tmpnav_buffer *out, char **error_out) {
    double xy[2];
    uint8_t *data = malloc(STATE_LEN);
    if (data == NULL) {
        return fail(error_out, format_error("out of memory"));
    }
    xy[0] = x;
    xy[1] = y;
    memcpy(data, xy, STATE_LEN);
    out->data = data;
    out->len = STATE_LEN;
    return TMPNAV_OK;
}

static int32_t euclid_initial_state(void *opaque, tmpnav_buffer *state_out, char **error_out) {
    const context *ctx = opaque;
    const region *start = &ctx->regions[ctx->start];
    return make_state(start->cx, start->cy, state_out, error_out);
}

/* The target region of a call: the second trigger argument. */
static int32_t target_of(const context *ctx, const tmpnav_call *call, const region **target,
                         char **error_out) {
    if (call->n_trigger_args != 2) {
        return fail(error_out, format_error("expected (triggered ?from ?to), got %zu arguments",
                                            call->n_trigger_args));
    }
    *target = find_region(ctx, call->trigger_args[1]);
    if (*target == NULL) {
        return fail(error_out, format_error("region `%s` is not in the scenario",
                                            call->trigger_args[1]));
    }
    return TMPNAV_OK;
}

static int32_t position_of(const tmpnav_call *call, double xy[2], char **error_out) {
    if (call->state == NULL || call->state_len != STATE_LEN) {
        return fail(error_out, format_error("a state of %zu bytes; this plugin's states have %zu",
                                            call->state_len, (size_t)STATE_LEN));
    }
    memcpy(xy, call->state, STATE_LEN);
    return TMPNAV_OK;
}

static int32_t euclid_evaluate(void *opaque, const tmpnav_call *call, tmpnav_answer *answer,
                               char **error_out) {
    const context *ctx = opaque;
    const region *target;
    double xy[2];
    if (answer->n_values != 2) {
        return fail(error_out, format_error("expected room for 2 values, got %zu", answer->n_values));
    }
    if (target_of(ctx, call, &target, error_out) != TMPNAV_OK ||
        position_of(call, xy, error_out) != TMPNAV_OK) {
        return TMPNAV_ERROR;
    }
    if (make_state(target->cx, target->cy, &answer->state, error_out) != TMPNAV_OK) {
        return TMPNAV_ERROR;
    }
    answer->values[0] = ctx->scale * hypot(target->cx - xy[0], target->cy - xy[1]);
    answer->values[1] = 0.0;
    answer->feasible = 1;
    return TMPNAV_OK;
}

/* Exact from any state the planner can hand over: the robot is always at the centre of
   the region it is in, which is the `from` of the trigger. */
static int32_t euclid_lower_bound(void *opaque, const tmpnav_call *call, double *values_out,
                                  size_t n_values, uint8_t *known_out, char **error_out) {
    const context *ctx = opaque;
    const region *from, *target;
    if (n_values != 2 || target_of(ctx, call, &target, error_out) != TMPNAV_OK) {
        *known_out = 0;
        return n_values != 2 ? fail(error_out, format_error("expected room for 2 values")) : TMPNAV_ERROR;
    }
    from = find_region(ctx, call->trigger_args[0]);
    if (from == NULL) {
        *known_out = 0;
        return TMPNAV_OK;
    }
    values_out[0] = ctx->scale * hypot(target->cx - from->cx, target->cy - from->cy);
    values_out[1] = 0.0;
    *known_out = 1;
    return TMPNAV_OK;
}

static int32_t euclid_motion_plan(void *opaque, const tmpnav_call *call, tmpnav_motion_plan *plan_out,
                                  uint8_t *has_plan_out, char **error_out) {
    const context *ctx = opaque;
    const region *target;
    double xy[2], heading;
    tmpnav_waypoint *waypoints;
    size_t label_len;
    if (target_of(ctx, call, &target, error_out) != TMPNAV_OK ||
        position_of(call, xy, error_out) != TMPNAV_OK) {
        return TMPNAV_ERROR;
    }
    waypoints = calloc(2, sizeof *waypoints);
    label_len = strlen(target->name) + sizeof "#centre";
    plan_out->instantiation = malloc(label_len);
    if (waypoints == NULL || plan_out->instantiation == NULL) {
        free(waypoints);
        free(plan_out->instantiation);
        plan_out->instantiation = NULL;
        return fail(error_out, format_error("out of memory"));
    }
    snprintf(plan_out->instantiation, label_len, "%s#centre", target->name);
    heading = atan2(target->cy - xy[1], target->cx - xy[0]);
    waypoints[0].pose[0] = xy[0];
    waypoints[0].pose[1] = xy[1];
    waypoints[0].pose[2] = heading;
    waypoints[0].node = TMPNAV_NO_NODE;
    waypoints[1].pose[0] = target->cx;
    waypoints[1].pose[1] = target->cy;
    waypoints[1].pose[2] = heading;
    waypoints[1].node = TMPNAV_NO_NODE;
    plan_out->waypoints = waypoints;
    plan_out->n_waypoints = 2;
    *has_plan_out = 1;
    return TMPNAV_OK;
}

static void euclid_free_buffer(uint8_t *data, size_t len) {
    (void)len;
    free(data);
}

static void euclid_free_error(char *message) { free(message); }

static void euclid_free_motion_plan(tmpnav_motion_plan *plan) {
    free(plan->instantiation);
    free(plan->waypoints);
    plan->instantiation = NULL;
    plan->waypoints = NULL;
    plan->n_waypoints = 0;
}

static const tmpnav_plugin_table TABLE = {
    TMPNAV_PLUGIN_TABLE_HEADER,
    TMPNAV_FLAG_THREAD_SAFE, /* the context is read-only after create() */
    0u,
    "c-euclid",
    "0.1.0",
    "straight-line distance between region centres (C example)",
    euclid_create,
    destroy_context,
    euclid_fluents,
    euclid_initial_state,
    euclid_evaluate,
    euclid_lower_bound,
    NULL, /* dominates: positions are equal or incomparable */
    NULL, /* state_key: the 16 bytes are the key */
    euclid_motion_plan,
    euclid_free_buffer,
    euclid_free_error,
    euclid_free_motion_plan,
    /* ABI 1.1: the sizes of the 1.1 structs, then the 1.1 entry points. A straight line
       has one outcome, so there are no alternatives: the host asks evaluate(). */
    TMPNAV_PLUGIN_TABLE_SIZES_1_1,
    NULL, /* evaluate_alternatives */
    NULL, /* free_answer_set */
    NULL, /* dominance_key: no dominates() either */
    /* ABI 1.2: the sizes of the 1.2 structs, then the 1.2 entry points. A straight line is
       one step, so nothing is planned stepwise: the host asks evaluate(). */
    TMPNAV_PLUGIN_TABLE_SIZES_1_2,
    NULL, /* evaluate_steps */
    NULL, /* free_step_set */
    /* ABI 1.3: the 1.3 size words, then dominance_bounds (no dominates(), so no bounds). */
    TMPNAV_PLUGIN_TABLE_SIZES_1_3,
    NULL, /* dominance_bounds */
    /* ABI 1.4: the 1.4 size words, then evaluate_step_family and free_step_family (not
       stepwise, so no step families). */
    TMPNAV_PLUGIN_TABLE_SIZES_1_4,
    NULL, /* evaluate_step_family */
    NULL, /* free_step_family */
};

TMPNAV_EXPORT const tmpnav_plugin_table *tmpnav_plugin_v1(void) { return &TABLE; }
