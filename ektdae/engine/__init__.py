"""The engine: IDA integration of one region (compiled callbacks) and the shooting equations with Newton."""
