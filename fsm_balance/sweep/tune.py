"""placeholder"""
def add_arguments(p): pass
def main_tune(args): return 0
