"""A macOS universal ("fat") binary from thin Mach-O libraries, without Apple's lipo.

The FMI 2 folder ``darwin64`` has to serve Intel and Apple-silicon Macs with one file, so the two
thin libraries the compiler writes are joined: a big-endian fat header, one ``fat_arch`` record
per slice (CPU type and subtype copied from the slice's own Mach-O header), then each slice at an
offset aligned to 2**14 bytes (the page size of arm64 macOS).
"""

from __future__ import annotations

import struct

FAT_MAGIC = 0xCAFEBABE
MH_MAGIC_64 = 0xFEEDFACF
ALIGN_LOG2 = 14


def _cpu(slice_: bytes) -> tuple[int, int]:
    magic, cputype, cpusubtype = struct.unpack_from("<III", slice_)
    if magic != MH_MAGIC_64:
        raise ValueError("not a little-endian 64-bit Mach-O file")
    return cputype, cpusubtype


def universal_binary(slices: list[bytes]) -> bytes:
    """Join thin 64-bit Mach-O images into one universal binary.

    Parameters
    ----------
    slices : list of bytes
        The thin images, one per architecture.

    Returns
    -------
    bytes
        The universal binary (readable by ``lipo -info`` / ``llvm-lipo -info``).
    """
    align = 1 << ALIGN_LOG2
    header = struct.pack(">II", FAT_MAGIC, len(slices))
    offset = -(-(len(header) + 20 * len(slices)) // align) * align
    records, body = [], b""
    for index, image in enumerate(slices):
        cputype, cpusubtype = _cpu(image)
        records.append(struct.pack(">iiIII", cputype, cpusubtype, offset, len(image), ALIGN_LOG2))
        last = index == len(slices) - 1
        padded = image if last else image + b"\0" * (-len(image) % align)
        body += padded
        offset += len(padded)
    start = header + b"".join(records)
    return start + b"\0" * (-len(start) % align) + body
