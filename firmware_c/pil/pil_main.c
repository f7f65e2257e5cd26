/*
 * pil_main.c - the processor-in-the-loop image's application loop: the flight library
 * (libap_<variant>.a, unchanged) driven over two semihosting pipes in lockstep with the host
 * (hil/pil/target.py; the frames: ap_pil_frame.h, generated from hil/pil/frame.py).
 *
 *   1. the pipe names from the semihosting command line ("ap_pil IN OUT"); open IN, then OUT
 *      (the host opens them so that neither order blocks it)
 *   2. SysTick on the processor clock; under QEMU's -icount its count is a count of
 *      instructions: calibrated with a loop of known length (HELLO.cal_*)
 *   3. read SETUP and the ap_params_t bytes once; ap_params_check; write HELLO
 *   4. per INPUT frame: the command (STEP: ap_step timed by SysTick; SET_REFERENCE: the set
 *      point u_d, depth_d, psi_d in state[0..2]), then one OUTPUT record
 *   5. STOP: the last record, then exit 0; end of file, a bad frame or a fault: exit 1
 *
 * The loop owns time and I/O (STYLE.md habit 1), as target/main.c; the library is the same.
 */
#include "ap_autopilot.h"
#include "ap_pil_frame.h"
#include "pil_semihost.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010U)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014U)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018U)
#define SYST_CSR_ENABLE_CPUCLK 5U /* ENABLE | CLKSOURCE (the processor clock), no interrupt */
#define SYST_MASK 0x00FFFFFFU
#define CAL_LOOPS 100000U         /* 2 instructions each: 200,000 instructions */
#define CMDLINE_SIZE 512U

static ap_params_t params;
static ap_state_t state;
static ap_pil_setup_t setup;
static ap_pil_hello_t hello;
static ap_pil_input_t frame_in;
static ap_pil_output_t frame_out;
static ap_output_t last_out; /* the last STEP's output (zero before the first) */
static char cmdline[CMDLINE_SIZE];

static void fail(const char *why) __attribute__((noreturn));
static void fail(const char *why)
{
    pil_sh_puts("ap_pil: ");
    pil_sh_puts(why);
    pil_sh_puts("\n");
    pil_sh_exit(0);
}

/* a fault is a clear error on the host, never a hang */
void HardFault_Handler(void);
void MemManage_Handler(void);
void BusFault_Handler(void);
void UsageFault_Handler(void);
void HardFault_Handler(void) { fail("HardFault"); }
void MemManage_Handler(void) { fail("MemManage fault"); }
void BusFault_Handler(void) { fail("BusFault"); }
void UsageFault_Handler(void) { fail("UsageFault"); }

static uint32_t systick(void) { return SYST_CVR; }

/* SysTick counts down: the ticks from a to b */
static uint32_t elapsed(uint32_t a, uint32_t b) { return (a - b) & SYST_MASK; }

/* n iterations of two instructions (subs, bne) */
static void spin(uint32_t n)
{
    uint32_t left = n;
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(left) : : "cc");
}

static uint32_t spin_ticks(uint32_t n)
{
    const uint32_t t0 = systick();
    spin(n);
    const uint32_t t1 = systick();
    return elapsed(t0, t1);
}

static uint32_t fpscr(void)
{
    uint32_t r = 0U;
#if defined(__ARM_FP)
    __asm__ volatile("vmrs %0, fpscr" : "=r"(r));
#endif
    return r;
}

/* the two words after the program name: IN and OUT, split in place */
static void pipe_names(char **in_name, char **out_name)
{
    char *words[3] = {NULL, NULL, NULL};
    uint32_t n = 0U;
    char *p = cmdline;
    while ((*p != '\0') && (n < 3U)) {
        while (*p == ' ') {
            ++p;
        }
        if (*p != '\0') {
            words[n] = p;
            ++n;
            while ((*p != ' ') && (*p != '\0')) {
                ++p;
            }
            if (*p == ' ') {
                *p = '\0';
                ++p;
            }
        }
    }
    if (n != 3U) {
        fail("usage: -semihosting-config enable=on,target=native,arg=ap_pil,arg=IN,arg=OUT");
    }
    *in_name = words[1];
    *out_name = words[2];
}

static uint32_t variant_code(void)
{
#if defined(AP_SCALAR_FIXED)
    return AP_PIL_VARIANT_FIXED;
#else
    return AP_PIL_VARIANT_FLOAT;
#endif
}

static uint32_t flags_of(const ap_telemetry_t *tm)
{
    uint32_t f = 0U;
    f |= tm->saturated_surge ? AP_PIL_FLAG_SATURATED_SURGE : 0U;
    f |= tm->saturated_roll ? AP_PIL_FLAG_SATURATED_ROLL : 0U;
    f |= tm->saturated_depth ? AP_PIL_FLAG_SATURATED_DEPTH : 0U;
    f |= tm->saturated_heading ? AP_PIL_FLAG_SATURATED_HEADING : 0U;
    f |= tm->limited_x_prop_up ? AP_PIL_FLAG_LIMITED_X_PROP_UP : 0U;
    f |= tm->limited_x_prop_down ? AP_PIL_FLAG_LIMITED_X_PROP_DOWN : 0U;
    f |= tm->limited_delta_s_up ? AP_PIL_FLAG_LIMITED_DELTA_S_UP : 0U;
    f |= tm->limited_delta_s_down ? AP_PIL_FLAG_LIMITED_DELTA_S_DOWN : 0U;
    return f;
}

/* the ticks of one ap_step as instructions: (ticks - empty) * cal_instructions / cal_ticks */
static uint32_t instructions(uint32_t ticks)
{
    const uint32_t net = (ticks > hello.empty_ticks) ? (ticks - hello.empty_ticks) : 0U;
    const uint64_t scaled = ((uint64_t)net * hello.cal_instructions) + (hello.cal_ticks / 2U);
    return (hello.cal_ticks > 0U) ? (uint32_t)(scaled / hello.cal_ticks) : 0U;
}

static void step(ap_output_t *out)
{
    ap_input_t in;
    in.t_s = frame_in.t_s;
    for (uint32_t i = 0U; i < AP_N_STATES; ++i) {
        in.state[i] = frame_in.state[i];
    }
    in.has_measured = frame_in.has_measured != 0U;
    for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
        in.measured[i] = frame_in.measured[i];
    }
    const uint32_t t0 = systick();
    ap_step(&params, &state, &in, out);
    const uint32_t t1 = systick();
    frame_out.systick_ticks = elapsed(t0, t1);
    frame_out.instructions = instructions(frame_out.systick_ticks);
}

static void answer(const ap_output_t *out)
{
    const ap_telemetry_t *tm = &state.telemetry;
    frame_out.seq = frame_in.seq;
    frame_out.mode = state.mode;
    frame_out.failsafe_cause = state.failsafe_cause;
    frame_out.ticks = state.ticks;
    frame_out.restarts = state.restarts;
    frame_out.nan_count = ap_nan_count(&params, &state);
    frame_out.out[0] = out->x_prop_n;
    frame_out.out[1] = out->k_prop_nm;
    frame_out.out[2] = out->delta_s;
    frame_out.out[3] = out->delta_r;
    frame_out.fins[0] = out->fins.upper_rudder_rad;
    frame_out.fins[1] = out->fins.lower_rudder_rad;
    frame_out.fins[2] = out->fins.port_stern_rad;
    frame_out.fins[3] = out->fins.stbd_stern_rad;
    frame_out.tm_t_s = tm->t_s;
    frame_out.tm_u_ref = tm->u_ref;
    frame_out.tm_u_ref_dot = tm->u_ref_dot;
    frame_out.tm_depth_ref = tm->depth_ref;
    frame_out.tm_psi_ref = tm->psi_ref;
    frame_out.tm_theta_d = tm->theta_d;
    frame_out.tm_sigma = tm->sigma;
    for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
        frame_out.tm_inputs[i] = tm->gamma[i];
    }
    frame_out.tm_segment = tm->segment;
    frame_out.tm_depth_mode = tm->depth_mode;
    frame_out.tm_flags = flags_of(tm);
}

int main(void)
{
    char *in_name = NULL;
    char *out_name = NULL;
    if (pil_sh_cmdline(cmdline, CMDLINE_SIZE) != 0) {
        fail("no semihosting command line");
    }
    pipe_names(&in_name, &out_name);
    const int32_t fd_in = pil_sh_open(in_name, PIL_SH_MODE_RB);
    const int32_t fd_out = (fd_in >= 0) ? pil_sh_open(out_name, PIL_SH_MODE_WB) : -1;
    if (fd_out < 0) {
        fail("cannot open the pipes");
    }

    SYST_RVR = SYST_MASK;
    SYST_CVR = 0U;
    SYST_CSR = SYST_CSR_ENABLE_CPUCLK;
    {
        const uint32_t t0 = systick();
        const uint32_t t1 = systick();
        hello.empty_ticks = elapsed(t0, t1);
    }
    const uint32_t once = spin_ticks(CAL_LOOPS);
    const uint32_t twice = spin_ticks(2U * CAL_LOOPS);
    hello.cal_instructions = 2U * CAL_LOOPS;
    hello.cal_ticks = twice - once;

    if (pil_sh_read_all(fd_in, &setup, (uint32_t)sizeof(setup)) != 0) {
        fail("end of file before SETUP");
    }
    hello.magic = AP_PIL_MAGIC;
    hello.version = AP_PIL_VERSION;
    hello.variant = variant_code();
    hello.sizeof_params = (uint32_t)sizeof(ap_params_t);
    hello.sizeof_input = (uint32_t)sizeof(ap_pil_input_t);
    hello.sizeof_output = (uint32_t)sizeof(ap_pil_output_t);
    hello.fpscr = fpscr();
    const int ok_setup = (setup.magic == AP_PIL_MAGIC) && (setup.version == AP_PIL_VERSION) &&
                         (setup.variant == hello.variant) &&
                         (setup.sizeof_params == hello.sizeof_params);
    if (!ok_setup) {
        hello.status = AP_PIL_STATUS_BAD_SETUP;
    } else if (pil_sh_read_all(fd_in, &params, (uint32_t)sizeof(params)) != 0) {
        fail("end of file in the params");
    } else {
        hello.status = ap_params_check(&params);
    }
    if (pil_sh_write_all(fd_out, &hello, (uint32_t)sizeof(hello)) != 0) {
        fail("cannot write HELLO");
    }
    if (hello.status != AP_OK) {
        fail("SETUP or params refused (HELLO.status)");
    }

    ap_init(&params, &state);
    uint32_t seq = 0U;
    int running = 1;
    while (running != 0) {
        if (pil_sh_read_all(fd_in, &frame_in, (uint32_t)sizeof(frame_in)) != 0) {
            fail("end of file: the host is gone");
        }
        frame_out.status = AP_PIL_STATUS_OK;
        frame_out.instructions = 0U;
        frame_out.systick_ticks = 0U;
        if (frame_in.seq != seq) {
            frame_out.status = AP_PIL_STATUS_BAD_SEQUENCE;
        } else if (frame_in.cmd == AP_PIL_CMD_STEP) {
            step(&last_out);
        } else if (frame_in.cmd == AP_PIL_CMD_RESET) {
            ap_reset(&state);
        } else if (frame_in.cmd == AP_PIL_CMD_FAILSAFE) {
            ap_enter_failsafe(&state, frame_in.arg);
        } else if (frame_in.cmd == AP_PIL_CMD_CLEAR_FAILSAFE) {
            ap_clear_failsafe(&state);
        } else if (frame_in.cmd == AP_PIL_CMD_SET_REFERENCE) {
            if (!ap_set_reference(&state, frame_in.state[0], frame_in.state[1],
                                  frame_in.state[2])) {
                frame_out.status = AP_PIL_STATUS_BAD_COMMAND;
            }
        } else if (frame_in.cmd == AP_PIL_CMD_CLEAR_REFERENCE) {
            ap_clear_reference(&state);
        } else if (frame_in.cmd == AP_PIL_CMD_STOP) {
            running = 0;
        } else {
            frame_out.status = AP_PIL_STATUS_BAD_COMMAND;
        }
        answer(&last_out);
        if (pil_sh_write_all(fd_out, &frame_out, (uint32_t)sizeof(frame_out)) != 0) {
            fail("cannot write OUTPUT");
        }
        if (frame_out.status != AP_PIL_STATUS_OK) {
            fail("bad INPUT frame (OUTPUT.status)");
        }
        ++seq;
    }
    pil_sh_exit(1);
}
