"""Link layer: byte transports, MAVLink channels (pymavlink codec), message routing, tlog."""
