"""eegctl.identify"""
