# The public names of eegctl.io and where each lives. __init__.py loads them lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the interface.
from .annotations import (
    ChbmitSummary,
    Seizure,
    find_seizures,
    find_summary,
    parse_chbmit_summary,
    read_wfdb_seizures,
)
from .atomic import write_json_atomic, write_npz_atomic, write_text_atomic
from .channels import resolve_channels
from .describe import describe_recording
from .edf import (
    ChannelInfo,
    Recording,
    RecordingInfo,
    read_edf_header,
    read_info,
    read_recording,
)

__all__ = [
    "ChbmitSummary", "Seizure", "find_seizures", "find_summary", "parse_chbmit_summary",
    "read_wfdb_seizures", "write_json_atomic", "write_npz_atomic", "write_text_atomic",
    "describe_recording", "ChannelInfo", "Recording", "RecordingInfo", "read_edf_header",
    "read_info", "read_recording", "resolve_channels",
]
