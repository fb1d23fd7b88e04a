/* QEMU mps2-an386: code in ZBT SSRAM1 at 0x0000_0000, data in SSRAM2/3 at
 * 0x2000_0000 (both 4 MiB in QEMU). Only what the firmware needs is claimed
 * here; `cargo xtask bench firmware` reports what it uses. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 256K
}
