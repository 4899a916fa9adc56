"""Importers (docs/recordings.md): logged data in other formats converted into navbench
recordings (navbench.recording), one module per source format. Pipeline layer: files in, a
recording folder out; no JAX."""
