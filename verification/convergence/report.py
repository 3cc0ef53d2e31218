def write_report(runs, here):
    raise NotImplementedError
