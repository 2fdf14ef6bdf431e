/*
 * Minimal runtime of the bare-metal proof images (Cortex-M7, qemu-system-arm -M mps2-an500).
 *
 * Output and exit go through Arm semihosting (BKPT 0xAB), served by QEMU with
 * -semihosting-config enable=on,target=native. There is no printf: newlib's printf family
 * allocates (stdio buffers, dtoa's Balloc), so this file formats integers and doubles itself.
 *
 * Usable from C and C++.
 */
#ifndef WBC_TESTS_BAREMETAL_BM_RUNTIME_H
#define WBC_TESTS_BAREMETAL_BM_RUNTIME_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Exit statuses the runtime itself uses (main's own return value is passed through). */
enum {
  BM_EXIT_OK = 0,
  BM_EXIT_FAULT = 3,        /* HardFault / MemManage / BusFault / UsageFault / unexpected IRQ */
  BM_EXIT_STACK_OVERFLOW = 4,
  BM_EXIT_HEAP_TRAP = 86,   /* any malloc/free/new/delete path was reached */
  BM_EXIT_PURE_VIRTUAL = 87,
  BM_EXIT_ABORT = 88,
  BM_EXIT_ASSERT = 89
};

/* ---- semihosting text output -------------------------------------------------------- */
void bm_puts(const char* s);              /* SYS_WRITE0; no newline added */
void bm_put_u32(uint32_t v);              /* decimal */
void bm_put_i32(int32_t v);               /* decimal */
void bm_put_hex32(uint32_t v);            /* 0x%08x */
void bm_put_f64(double v, int decimals);  /* fixed point, decimals in [0, 9]; nan / inf spelled out */
void bm_put_sci(double v, int digits);   /* d.ddde+XX with digits decimals in [0, 9] */
/* Formats into buf (always NUL-terminated, truncated to len); returns the length written. */
size_t bm_format_f64(char* buf, size_t len, double v, int decimals);
size_t bm_format_sci(char* buf, size_t len, double v, int digits);

/* ---- semihosting command line ------------------------------------------------------- */
/* Copies the semihosting command line *without* the image name (argv[0]) into buf and
 * returns its length; returns 0 and sets buf to "" if there are no arguments. The wrapper
 * toolchains/run-mps2-an500.sh passes its extra arguments with -append. */
size_t bm_cmdline_args(char* buf, size_t len);

/* ---- stack ------------------------------------------------------------------------- */
/* The reset handler paints the whole stack with BM_STACK_PAINT before anything else runs. */
#define BM_STACK_PAINT 0xC5A5C5A5u
uint32_t bm_stack_size_bytes(void);
/* Bytes of stack ever touched since reset (highest painted word that was overwritten). */
uint32_t bm_stack_high_water_bytes(void);
/* Non-zero if the lowest stack word was overwritten (the stack may have overflowed). */
int bm_stack_overflowed(void);

/* ---- the controller's state in DTCM ------------------------------------------------ */
/* Places a zero-initialised object in the 128 KiB DTCM region (mps2_an500.ld): the link fails
 * if the objects so marked outgrow it. Its size so far: */
#define BM_DTCM __attribute__((section(".bss.dtcm")))
uint32_t bm_dtcm_used_bytes(void);

/* ---- exit ---------------------------------------------------------------------------- */
/* Prints the stack report and ends the QEMU run with this status (SYS_EXIT_EXTENDED,
 * reason ADP_Stopped_ApplicationExit, subcode = status). */
__attribute__((noreturn)) void bm_exit(int status);
/* Prints "<what>" and ends the run with status, without the stack report. */
__attribute__((noreturn)) void bm_fail(const char* what, int status);

#ifdef __cplusplus
}
#endif

#endif /* WBC_TESTS_BAREMETAL_BM_RUNTIME_H */
