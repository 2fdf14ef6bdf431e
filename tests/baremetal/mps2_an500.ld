/*
 * Linker script of the bare-metal proof images: Arm MPS2 board, AN500 FPGA image (Cortex-M7),
 * as modelled by qemu-system-arm -M mps2-an500 (QEMU hw/arm/mps2.c, AN385/AN386/AN500 map):
 *
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MiB   (the vector table is fetched from 0: VTOR=0)
 *   0x00400000 .. 0x007fffff  mirror of SSRAM1
 *   0x20000000 .. 0x203fffff  ZBT SSRAM2&3, 4 MiB
 *   0x20400000 .. 0x207fffff  mirror of SSRAM2&3
 *   0x60000000 .. 0x60ffffff  PSRAM, 16 MiB      (AN500 only; unused here)
 *   0x40004000                CMSDK APB UART0    (unused: output goes through semihosting)
 *
 * SSRAM1 plays the part of on-chip flash (code, read-only data, .data's load image) and
 * SSRAM2&3 that of on-chip SRAM. The reset handler copies .data as it would from flash.
 *
 * The stack comes first in RAM: an overflow runs below 0x20000000 into the reserved region
 * (where QEMU ignores writes) instead of silently corrupting .data/.bss, and the painted
 * lowest stack word tells that it happened (bm_stack_overflowed()).
 *
 * The controller's state (objects marked BM_DTCM, bm_runtime.h: the Model and the controller,
 * which holds its Data) goes into DTCM, the top 128 KiB of SSRAM2&3: the size of a Cortex-M7
 * part's data tightly-coupled memory (e.g. an STM32H7's 128 KB DTCM, zero wait states), so that
 * the link fails ("region `DTCM' overflowed") the day that state outgrows it.
 *
 * There is deliberately no heap and no `end` / `__end__` symbol: a real _sbrk cannot link.
 */
ENTRY(Reset_Handler)

STACK_SIZE = DEFINED(__bm_stack_size) ? __bm_stack_size : 0x10000; /* 64 KiB */

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M - 128K
  DTCM  (rw)  : ORIGIN = 0x203E0000, LENGTH = 128K
}

SECTIONS
{
  .isr_vector : ALIGN(128)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    *(.text.Reset_Handler)
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
  } > FLASH

  .rodata : ALIGN(8)
  {
    *(.rodata .rodata.* .gnu.linkonce.r.*)
  } > FLASH

  /* Unwind index/tables: present for libgcc helpers even with -fno-exceptions. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .preinit_array : ALIGN(4)
  {
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > FLASH

  .init_array : ALIGN(4)
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  /* Never run (the image does not exit through libc); kept so nothing is silently lost. */
  .fini_array : ALIGN(4)
  {
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
  } > FLASH

  .stack (NOLOAD) : ALIGN(8)
  {
    __stack_limit = .;
    . = . + STACK_SIZE;
    . = ALIGN(8);
    __stack_top = .;
  } > RAM

  /* Zero-initialised like .bss (startup.c); its input sections are named .bss.dtcm so that the
     compiler emits them without contents, and they are taken here before .bss sees them. */
  .dtcm (NOLOAD) : ALIGN(8)
  {
    __dtcm_start__ = .;
    *(.bss.dtcm .bss.dtcm.*)
    . = ALIGN(4);
    __dtcm_end__ = .;
  } > DTCM

  .data : ALIGN(8)
  {
    __data_start__ = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > FLASH
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8)
  {
    __bss_start__ = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  /* Thread-local storage would need a runtime this image does not have. */
  .tdata : { *(.tdata .tdata.*) }
  .tbss : { *(.tbss .tbss.*) }
  ASSERT(SIZEOF(.tdata) == 0 && SIZEOF(.tbss) == 0, "bare-metal image: thread-local storage is not supported")

  .ARM.attributes 0 : { KEEP(*(.ARM.attributes)) }
  .comment 0 : { *(.comment) }
  .debug_info 0 : { *(.debug_info .gnu.linkonce.wi.*) }
  .debug_abbrev 0 : { *(.debug_abbrev) }
  .debug_line 0 : { *(.debug_line .debug_line.* .debug_line_end) }
  .debug_frame 0 : { *(.debug_frame) }
  .debug_str 0 : { *(.debug_str) }
  .debug_loc 0 : { *(.debug_loc) }
  .debug_ranges 0 : { *(.debug_ranges) }
  .debug_aranges 0 : { *(.debug_aranges) }
  .debug_line_str 0 : { *(.debug_line_str) }
  .debug_loclists 0 : { *(.debug_loclists) }
  .debug_rnglists 0 : { *(.debug_rnglists) }
}
