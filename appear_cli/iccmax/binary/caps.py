"""Caps applied while reading a binary profile (one place for each constant).

Every count or size read from a file is checked against the bytes that remain and against
these caps *before* anything is allocated, so a hostile header cannot make the reader
allocate more than a small multiple of the file itself.
"""

#: Largest binary profile read or written (bytes).
MAX_PROFILE_BYTES = 512 * 1024 * 1024
#: Largest number of tag-table entries.
MAX_TAGS = 4096
#: Largest number of values in one array (numbers, CLUT entries, curve samples).
MAX_VALUES = 1 << 26
#: Largest number of processing elements in one multiProcessElementType or sub-element list.
MAX_ELEMENTS = 65535
#: Largest nesting depth of sub-elements, tag arrays and tag structures.
MAX_DEPTH = 16
#: Largest number of channels of an element or a CLUT.
MAX_CHANNELS = 65535
#: Largest number of calculator operations in one function.
MAX_OPS = 1 << 22
