/* STM32F405xG (1 MiB flash, 128 KiB SRAM1+2, 64 KiB CCM): the `stm32f405`
 * binary's layout (build.rs links it into that binary only).
 *
 * Flash sectors: 0-3 16 KiB, 4 64 KiB, 5-11 128 KiB. The reset vector
 * table must sit at 0x0800_0000 (sector 0); the motion table's record has
 * sector 1 (0x0800_4000, 16 KiB) to itself, so code starts at sector 2
 * (`_stext`). Nothing is linked into sectors 0's tail or 1: the vector
 * table ends long before 0x0800_4000 (asserted below) and `.text`,
 * `.rodata` and `.data`'s initial values follow `_stext`. A 16 KiB sector
 * erases in about 0.4 s (x8 parallelism); a 128 KiB one would take 2 s.
 *
 * CCM (0x1000_0000) is not used: QEMU's netduinoplus2 does not map it, and
 * DMA cannot reach it. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}

/* Sector 2 on: code, read-only data, the initial values of .data. */
_stext = ORIGIN(FLASH) + 32K;

/* The motion table's sector (firmware/src/board/stm32f405.rs: TABLE_*). */
_gaitlab_table_start = ORIGIN(FLASH) + 16K;
_gaitlab_table_end = ORIGIN(FLASH) + 32K;
