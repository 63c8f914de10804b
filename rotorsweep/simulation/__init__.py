"""A case in, a result file out: the plan of a run and its record, the steady response, waterfalls,
and the guards that refuse a run before it starts."""
