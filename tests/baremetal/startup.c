/*
 * Vector table, reset handler and fault handlers of the bare-metal proof images
 * (Cortex-M7 on qemu-system-arm -M mps2-an500; see mps2_an500.ld for the memory map).
 *
 * Reset sequence:
 *   1. (asm, before any compiler-generated code) grant full access to CP10/CP11 in CPACR so
 *      the FPU is on before the first floating-point instruction; DSB + ISB.
 *   2. (asm) paint the whole stack below the current SP with BM_STACK_PAINT, for the
 *      high-water mark.
 *   3. copy .data from its load address, zero .bss and .dtcm (the controller's state).
 *   4. run .preinit_array and .init_array (static constructors).
 *   5. bm_exit(main()).
 * Static destructors are never run: the image never returns to anything.
 */
#include "bm_runtime.h"

#include <stdint.h>

/* Linker-script symbols (mps2_an500.ld). */
extern uint32_t __stack_limit[];
extern uint32_t __stack_top[];
extern uint32_t __data_load__[];
extern uint32_t __data_start__[];
extern uint32_t __data_end__[];
extern uint32_t __bss_start__[];
extern uint32_t __bss_end__[];
extern uint32_t __dtcm_start__[];
extern uint32_t __dtcm_end__[];
typedef void (*bm_init_fn)(void);
extern bm_init_fn __preinit_array_start[];
extern bm_init_fn __preinit_array_end[];
extern bm_init_fn __init_array_start[];
extern bm_init_fn __init_array_end[];

extern int main(void);

void Reset_Handler(void);
void bm_fault_entry(void);
__attribute__((noreturn, used)) void bm_reset_c(void);
__attribute__((noreturn, used)) void bm_fault_c(const uint32_t* frame, uint32_t exc_return);

/* ---- vector table: 16 system exceptions + the AN500's 32 external interrupts ---------- */
typedef void (*bm_vector)(void);
#define BM_NUM_IRQ 32
__attribute__((section(".isr_vector"), used)) const bm_vector bm_vector_table[16 + BM_NUM_IRQ] = {
    (bm_vector)(uintptr_t)__stack_top, /* 0: initial MSP */
    Reset_Handler,                     /* 1: Reset */
    bm_fault_entry,                    /* 2: NMI */
    bm_fault_entry,                    /* 3: HardFault */
    bm_fault_entry,                    /* 4: MemManage */
    bm_fault_entry,                    /* 5: BusFault */
    bm_fault_entry,                    /* 6: UsageFault */
    0, 0, 0, 0,                        /* 7-10: reserved */
    bm_fault_entry,                    /* 11: SVCall */
    bm_fault_entry,                    /* 12: DebugMonitor */
    0,                                 /* 13: reserved */
    bm_fault_entry,                    /* 14: PendSV */
    bm_fault_entry,                    /* 15: SysTick */
    [16 ... 16 + BM_NUM_IRQ - 1] = bm_fault_entry, /* nothing enables an IRQ: any is a bug */
};

/* ---- reset -------------------------------------------------------------------------- */
__attribute__((naked, noreturn, used)) void Reset_Handler(void) {
  __asm__ volatile(
      /* CPACR (0xE000ED88) |= CP10, CP11 full access (bits 20..23) */
      "movw r0, #0xED88\n"
      "movt r0, #0xE000\n"
      "ldr  r1, [r0]\n"
      "orr  r1, r1, #(0xF << 20)\n"
      "str  r1, [r0]\n"
      "dsb\n"
      "isb\n"
      /* SP is loaded from vector 0 by the core; set it again for loaders that jump here. */
      "movw r0, #:lower16:__stack_top\n"
      "movt r0, #:upper16:__stack_top\n"
      "mov  sp, r0\n"
      /* paint [__stack_limit, sp) */
      "movw r0, #:lower16:__stack_limit\n"
      "movt r0, #:upper16:__stack_limit\n"
      "mov  r1, sp\n"
      "movw r2, #0xC5A5\n"
      "movt r2, #0xC5A5\n"
      "1:\n"
      "cmp  r0, r1\n"
      "bhs  2f\n"
      "str  r2, [r0], #4\n"
      "b    1b\n"
      "2:\n"
      "b    bm_reset_c\n");
}

void bm_reset_c(void) {
  volatile uint32_t* dst = __data_start__;
  const volatile uint32_t* src = __data_load__;
  while (dst < __data_end__) *dst++ = *src++;
  for (volatile uint32_t* p = __bss_start__; p < __bss_end__; ++p) *p = 0u;
  for (volatile uint32_t* p = __dtcm_start__; p < __dtcm_end__; ++p) *p = 0u;

  for (bm_init_fn* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (bm_init_fn* f = __init_array_start; f < __init_array_end; ++f) (*f)();

  bm_exit(main());
}

/* ---- stack report ------------------------------------------------------------------- */
uint32_t bm_dtcm_used_bytes(void) { return (uint32_t)((uintptr_t)__dtcm_end__ - (uintptr_t)__dtcm_start__); }

uint32_t bm_stack_size_bytes(void) {
  return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)__stack_limit);
}

uint32_t bm_stack_high_water_bytes(void) {
  const volatile uint32_t* p = __stack_limit;
  while (p < __stack_top && *p == BM_STACK_PAINT) ++p;
  return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)p);
}

int bm_stack_overflowed(void) { return *(const volatile uint32_t*)__stack_limit != BM_STACK_PAINT; }

/* ---- faults ------------------------------------------------------------------------- */
/* Hands the exception frame (MSP or PSP, per EXC_RETURN bit 2) and EXC_RETURN to C. If SP is
 * below the stack (an overflow ran into the reserved region under RAM, where writes are lost),
 * the frame is garbage and the handler could not run there: SP is reset to the top of the
 * stack (the run ends anyway) and C is told so with a null frame. */
__attribute__((naked, used)) void bm_fault_entry(void) {
  __asm__ volatile(
      "tst   lr, #4\n"
      "ite   eq\n"
      "mrseq r0, msp\n"
      "mrsne r0, psp\n"
      "mov   r1, lr\n"
      "movw  r2, #:lower16:__stack_limit\n"
      "movt  r2, #:upper16:__stack_limit\n"
      "cmp   sp, r2\n"
      "bhs   1f\n"
      "movw  r2, #:lower16:__stack_top\n"
      "movt  r2, #:upper16:__stack_top\n"
      "mov   sp, r2\n"
      "movs  r0, #0\n"
      "1:\n"
      "b     bm_fault_c\n");
}

#define BM_REG(addr) (*(const volatile uint32_t*)(addr))

void bm_fault_c(const uint32_t* frame, uint32_t exc_return) {
  const uint32_t vect = BM_REG(0xE000ED04u) & 0x1FFu; /* ICSR.VECTACTIVE */
  static const char* const names[16] = {"thread", "reset",     "NMI",       "HardFault",
                                        "MemManage", "BusFault", "UsageFault", "rsvd7",
                                        "rsvd8",  "rsvd9",     "rsvd10",    "SVCall",
                                        "DebugMon", "rsvd13",   "PendSV",    "SysTick"};
  bm_puts("FAULT: ");
  if (vect < 16u) {
    bm_puts(names[vect]);
  } else {
    bm_puts("IRQ");
    bm_put_u32(vect - 16u);
  }
  bm_puts(" CFSR=");
  bm_put_hex32(BM_REG(0xE000ED28u));
  bm_puts(" HFSR=");
  bm_put_hex32(BM_REG(0xE000ED2Cu));
  bm_puts(" MMFAR=");
  bm_put_hex32(BM_REG(0xE000ED34u));
  bm_puts(" BFAR=");
  bm_put_hex32(BM_REG(0xE000ED38u));
  bm_puts(" EXC_RETURN=");
  bm_put_hex32(exc_return);
  if (frame == 0) {
    bm_puts("\nSTACK OVERFLOW: SP was below __stack_limit at the fault\n");
    bm_exit(BM_EXIT_STACK_OVERFLOW);
  }
  bm_puts("\n       stacked PC=");
  bm_put_hex32(frame[6]);
  bm_puts(" LR=");
  bm_put_hex32(frame[5]);
  bm_puts(" xPSR=");
  bm_put_hex32(frame[7]);
  bm_puts("\n");
  bm_exit(BM_EXIT_FAULT);
}
