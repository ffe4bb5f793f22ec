"""Register addresses and bits of the EtherCAT slave controller (ESC) this segment emulates.

Addresses and meanings are those of Beckhoff's ESCs (ESC datasheet, section II, common to
the ET1100 and the ET1200 this segment presents itself as); only the registers a master
uses are listed. All registers are little-endian.
"""

from __future__ import annotations

from typing import Final

# --- Information (read-only) ---------------------------------------------------------------
TYPE: Final = 0x0000
"""ESC type (u8), revision (u8), build (u16)."""
FMMU_COUNT: Final = 0x0004
"""Number of FMMUs supported (u8)."""
SYNC_MANAGER_COUNT: Final = 0x0005
"""Number of sync managers supported (u8)."""
RAM_SIZE: Final = 0x0006
"""Process data RAM size [KiB] (u8)."""
PORT_DESCRIPTOR: Final = 0x0007
"""Port types, two bits per port (u8)."""
FEATURES: Final = 0x0008
"""ESC features supported (u16); bit 2: distributed clocks, bit 3: 64-bit DC."""

# --- Station address -----------------------------------------------------------------------
STATION_ADDRESS: Final = 0x0010
"""Configured station address (u16), set by the master, used by FPxx commands."""
STATION_ALIAS: Final = 0x0012
"""Configured station alias (u16), loaded from SII word 4."""

# --- Data link layer -----------------------------------------------------------------------
DL_CONTROL: Final = 0x0100
"""DL control (u32): forwarding and loop control of the ports."""
DL_CONTROL_ALIAS: Final = 0x0103
"""DL control byte 3; bit 0 enables FPxx addressing by the station alias."""
DL_STATUS: Final = 0x0110
"""DL status (u16): PDI operational, link and loop of each port."""

# --- Application layer ---------------------------------------------------------------------
AL_CONTROL: Final = 0x0120
"""AL control (u16): requested state, bit 4 error acknowledge."""
AL_STATUS: Final = 0x0130
"""AL status (u16): state, bit 4 error indication."""
AL_STATUS_CODE: Final = 0x0134
"""AL status code (u16)."""
PDI_CONTROL: Final = 0x0140
"""PDI control (u8): the interface to the slave's microcontroller."""

# --- Watchdogs -----------------------------------------------------------------------------
WATCHDOG_DIVIDER: Final = 0x0400
"""Watchdog divider (u16): one watchdog increment is (divider + 2) · 40 ns."""
WATCHDOG_TIME_PDI: Final = 0x0410
"""PDI watchdog time (u16) [increments]."""
WATCHDOG_TIME_PROCESS_DATA: Final = 0x0420
"""Sync manager watchdog time (u16) [increments]; 0 disables it."""
WATCHDOG_STATUS_PROCESS_DATA: Final = 0x0440
"""Sync manager watchdog status (u16): bit 0 is 1 while it has not expired."""
WATCHDOG_COUNTER_PROCESS_DATA: Final = 0x0442
"""Sync manager watchdog expiries (u8)."""

# --- SII EEPROM interface ------------------------------------------------------------------
EEPROM_CONFIGURATION: Final = 0x0500
"""EEPROM configuration (u8): bit 0 gives the interface to the PDI."""
EEPROM_CONTROL: Final = 0x0502
"""EEPROM control/status (u16), see the EEPROM_* bits."""
EEPROM_ADDRESS: Final = 0x0504
"""EEPROM word address (u32)."""
EEPROM_DATA: Final = 0x0508
"""EEPROM data (8 bytes read, 2 written)."""

EEPROM_READ_SIZE_8: Final = 1 << 6
"""Control/status bit 6: a read fetches 8 bytes (else 4)."""
EEPROM_COMMAND_MASK: Final = 0x0700
"""Control/status bits 8..10: command."""
EEPROM_COMMAND_READ: Final = 0x0100
EEPROM_COMMAND_WRITE: Final = 0x0200
EEPROM_COMMAND_RELOAD: Final = 0x0400
EEPROM_ERROR_ACKNOWLEDGE: Final = 1 << 13
"""Control/status bit 13: missing acknowledge or invalid command."""
EEPROM_WRITE_ENABLE_ERROR: Final = 1 << 14
"""Control/status bit 14: a write command without write enable (bit 0)."""
EEPROM_BUSY: Final = 1 << 15
"""Control/status bit 15: an operation is in progress."""

# --- FMMUs and sync managers ---------------------------------------------------------------
FMMU_BASE: Final = 0x0600
"""First FMMU (16 bytes each)."""
FMMU_SIZE: Final = 16
SYNC_MANAGER_BASE: Final = 0x0800
"""First sync manager (8 bytes each)."""
SYNC_MANAGER_SIZE: Final = 8

# --- Distributed clocks --------------------------------------------------------------------
DC_RECEIVE_TIME_PORT0: Final = 0x0900
"""Receive time of port 0 (u32) [ns]; a write latches the receive times of all ports."""
DC_SYSTEM_TIME: Final = 0x0910
"""System time (u64) [ns]: local time + offset − delay."""
DC_RECEIVE_TIME_PROCESSING_UNIT: Final = 0x0918
"""Local time when the latching frame reached the processing unit (u64) [ns]."""
DC_SYSTEM_TIME_OFFSET: Final = 0x0920
"""System time offset (u64) [ns], written by the master."""
DC_SYSTEM_TIME_DELAY: Final = 0x0928
"""System time delay from the reference clock (u32) [ns], written by the master."""
DC_SYSTEM_TIME_DIFFERENCE: Final = 0x092C
"""System time difference (u32) [ns]: drift control's last error."""
DC_SPEED_COUNTER_START: Final = 0x0930
"""Speed counter start (u16)."""
DC_CYCLE_UNIT_CONTROL: Final = 0x0980
"""Cycle unit control (u8)."""
DC_ACTIVATION: Final = 0x0981
"""Activation (u8): bit 0 cyclic operation, bit 1 SYNC0, bit 2 SYNC1."""
DC_SYNC0_START_TIME: Final = 0x0990
"""Start time of cyclic operation (u64) [ns of system time]."""
DC_SYNC0_CYCLE_TIME: Final = 0x09A0
"""SYNC0 cycle time (u32) [ns]."""
DC_SYNC1_CYCLE_TIME: Final = 0x09A4
"""SYNC1 cycle time (u32) [ns]."""

DC_ACTIVATION_CYCLIC: Final = 1 << 0
DC_ACTIVATION_SYNC0: Final = 1 << 1

# --- Memory --------------------------------------------------------------------------------
REGISTER_SPACE_END: Final = 0x1000
"""First byte after the registers; process data RAM follows."""
MEMORY_SIZE: Final = 0x1400
"""Registers and 1 KiB of process data RAM, as an ET1200."""
