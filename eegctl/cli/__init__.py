"""eegctl.cli"""
