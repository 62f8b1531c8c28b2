"""eegctl.control"""
