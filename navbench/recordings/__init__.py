"""Recorded data (docs/recordings.md): the recording format read and checked (recording,
recording_csv), the truth a run follows, Table 1's or a recorded track (tracks), and a recording
replayed as a run's streams (replay).
"""
