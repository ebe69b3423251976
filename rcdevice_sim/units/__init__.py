"""The pipeline units of the device model, one module each."""
