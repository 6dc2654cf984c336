"""What a result is: the Record, the Dataset schema (units, long names, attrs), files written atomically."""
