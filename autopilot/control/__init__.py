"""Control laws of the autopilot (pure code): one Controller interface, several laws."""
